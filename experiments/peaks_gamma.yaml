# @package _global_
# Paper section 4.1: the RBF shape parameter on the peaks function (RBF-GE gamma 1 -> 0.01
# and RBF-IMQ gamma 0.01 -> 10 lower the error by about 10x in the paper).
#   python -m sphpf.run +experiment=peaks_gamma
#   python reports/peaks.py multirun/peaks_gamma/<date>
defaults:
  - override /scene: peaks
  - override /particles: lattice

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/peaks_gamma/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      kernel: rbf_ge,rbf_imq
      gamma: 0.001,0.01,0.1,1.0,10.0
      particles.n: 41,81,161
