# Random particles (paper Fig. 23), boundary particles on the exact curve, volume = area / n.
# jitter null: uniform random interior points; a number: the lattice jittered by that
# fraction of the spacing (0.3 = 30 %).
defaults:
  - base_particles
  - _self_
distribution: random
n: 81             # unused (structured square scenes only)
spacing: null
jitter: null
seed: ${seed}
structured: false
