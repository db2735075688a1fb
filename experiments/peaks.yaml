# @package _global_
# Paper section 4.1, Figs. 9-11: every kernel family on the peaks function at 41, 81 and 161
# particles per side (default shape parameters).
#   python -m sphpf.run +experiment=peaks
#   python reports/peaks.py multirun/peaks/<date>
defaults:
  - override /scene: peaks
  - override /particles: lattice

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/peaks/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      kernel: sph_gauss,sph_cubic,sph_wendland,rbf_ge,rbf_imq,mls_s3,mls_s4
      particles.n: 41,81,161
