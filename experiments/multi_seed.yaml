# @package _global_
# Paper section 4.4, Figs. 26-29: 4 seeds with random orientations (scene.seed) in the 6 x 6
# square with an insulated circular obstacle of radius 0.5 at its centre, mesh particles at
# spacing 0.02, RBF-GE (gamma 0.01), mode 4, gamma0 9, latent heat K = 1.6, 1.8 and 2.0, dt = auto,
# to t = 0.4 (the paper: 4000 steps of 1e-4).
# The paper found: the solid fraction grows fast, then plateaus as rejected heat gathers between
# the dendrites (Fig. 28); at 4000 steps there is more solid at K = 1.6 than 1.8, and less at
# 2.0 (Figs. 28-29), as Kobayashi found.
#   python -m sphpf.run +experiment=multi_seed
#   python reports/multi_seed.py multirun/multi_seed/<date>
defaults:
  - override /scene: multi_seed
  - override /geometry: square_with_hole
  - override /narrow_band: "off"  # the paper's studies: psi on every particle

particles:
  spacing: 0.02
model:
  gamma0: 9.0
scene:
  count: 4
t_end: 0.4
output:
  every: 250

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/multi_seed/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      model.latent_heat: 1.6,1.8,2.0
