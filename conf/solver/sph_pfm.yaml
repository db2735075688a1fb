# The SPH-PFM particle solver (Eqs. 37-38) on the chosen geometry, particles and kernel.
defaults:
  - base_solver
  - _self_
name: sph_pfm
laplacian: 9   # not used by sph_pfm (the kernel family's weights define its Laplacian)
