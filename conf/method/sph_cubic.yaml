# @package _global_
# Method sph_cubic: the particle solver (Eqs. 37-38) with the sph_cubic interpolants; for sweeps that
# compare particles with the FD grid (+method=fd5,fd9,sph_cubic), where kernel= and solver= alone
# would run every kernel once more on the grid.
defaults:
  - override /solver: sph_pfm
  - override /kernel: sph_cubic
