# @package _global_
# Method rbf_imq: the particle solver (Eqs. 37-38) with the rbf_imq interpolants; for sweeps that
# compare particles with the FD grid (+method=fd5,fd9,rbf_imq), where kernel= and solver= alone
# would run every kernel once more on the grid.
defaults:
  - override /solver: sph_pfm
  - override /kernel: rbf_imq
