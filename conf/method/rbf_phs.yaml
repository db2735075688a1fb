# @package _global_
# Method rbf_phs: the particle solver (Eqs. 37-38) with the rbf_phs interpolants; for sweeps that
# compare particles with the FD grid (+method=fd5,fd9,rbf_phs), where kernel= and solver= alone
# would run every kernel once more on the grid.
defaults:
  - override /solver: sph_pfm
  - override /kernel: rbf_phs
