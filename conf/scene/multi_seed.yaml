# Several seeds, each with its own orientation (random from `seed`), paper Figs. 26-30.
defaults:
  - base_multi_seed
  - override /narrow_band@_global_.narrow_band: dendrite  # psi on the band: conf/scene/seed.yaml
  - _self_
name: multi_seed
count: 7          # number of seeds (the paper's Fig. 30)
radius: 0.1       # seed radius
min_gap: 0.5      # smallest distance between seeds and from the walls
seed: ${seed}
centres: null     # explicit centres [[x, y], ...]; null: count random ones min_gap apart
width: 0.0
dt_safety: 0.9
