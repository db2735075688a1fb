# Square lattice. particles.n sets particles per side on structured square scenes (peaks);
# particles.spacing the spacing elsewhere (null: the scene's default).
defaults:
  - base_particles
  - _self_
distribution: lattice
n: 81
spacing: null
jitter: 0.0       # random displacement, fraction of the spacing (0.3 = 30 %)
seed: ${seed}
