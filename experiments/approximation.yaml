# @package _global_
# Paper section 4.1, Figs. 8-11: the peaks function (Eq. 92 as the standard MATLAB peaks, DESIGN
# note 5) and its first derivatives on an n x n lattice over [-3, 3]^2: every kernel family at
# 41, 81 and 161 particles per side, the RBFs at shape parameters 0.01, 1 and 10.
# The paper found: the normalized SPH kernels are far less accurate than RBF and MLS (SPH-GE
# hardly converges, SPH-W better), MLS-S3 and MLS-S4 are alike, RBF-GE gamma 1 -> 0.01 and
# RBF-IMQ gamma 0.01 -> 10 each lower the error about 10x, RBF-GE at gamma 0.01 is the most
# accurate of all (Figs. 10-11); SPH kernels are the cheapest to build, MLS the dearest (Fig. 9).
# Hydra sweeps the product: the families without a shape parameter run once per gamma
# (identical runs of ~1 s; the report keeps one).
#   python -m sphpf.run +experiment=approximation
#   python reports/approximation.py multirun/approximation/<date>
defaults:
  - override /scene: peaks
  - override /particles: lattice

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/approximation/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      kernel: sph_gauss,sph_cubic,sph_wendland,rbf_ge,rbf_imq,mls_s3,mls_s4,rbf_phs
      gamma: 0.01,1.0,10.0
      particles.n: 41,81,161
