# @package _global_
# Method mls_s4: the particle solver (Eqs. 37-38) with the mls_s4 interpolants; for sweeps that
# compare particles with the FD grid (+method=fd5,fd9,mls_s4), where kernel= and solver= alone
# would run every kernel once more on the grid.
defaults:
  - override /solver: sph_pfm
  - override /kernel: mls_s4
