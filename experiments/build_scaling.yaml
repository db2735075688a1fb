# @package _global_
# Interpolant build cost against the number of centers: quadratic MLS (~21 neighbours) on
# 10^4, 10^5 and 10^6 particles. The per-center time should stay flat (linear cost).
#   python -m sphpf.run +experiment=build_scaling
#   python reports/build_scaling.py multirun/build_scaling/<date>
defaults:
  - override /scene: peaks
  - override /particles: lattice
  - override /kernel: mls_s4

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/build_scaling/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      particles.n: 100,316,1000
