# Normalized SPH, quintic Wendland kernel (Eq. 12, Shepard-normalized).
# Support radius 2.5 spacings: the smoothing length is h/2 (support 2 smoothing lengths).
defaults:
  - base_kernel
  - _self_
family: sph_wendland
h: 2.5              # support radius in particle spacings
degree: 0          # 0: SPH kernels are zero-order consistent (no polynomial basis)
max_condition: 1.0e30          # refuse local systems with a larger condition estimate
max_reproduction_error: 1.0e-6  # refuse weights that reproduce their polynomial degree worse
laplacian: corrected           # corrected (exact for quadratics on any stencil) | brookshaw (Eq. 22 as printed)
