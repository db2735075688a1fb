# Uniform random particles (paper Fig. 23) after 10 iterations of pair repulsion
# (particles.relax, sphpf.relaxation): without it their operators grow at any dt.
defaults:
  - base_particles
  - _self_
distribution: random
n: 81             # unused (structured square scenes only)
spacing: null
jitter: null
seed: ${seed}
structured: false
relax: 10
