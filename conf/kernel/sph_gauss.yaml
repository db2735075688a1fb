# Normalized SPH, Gaussian kernel (Eq. 10, Shepard-normalized by Eqs. 15-16).
# Support radius 3 spacings: the Gaussian's smoothing length is h/3 (truncated at R = 3).
defaults:
  - base_kernel
  - _self_
family: sph_gauss
h: 3.0              # support radius in particle spacings
degree: 0          # 0: SPH kernels are zero-order consistent (no polynomial basis)
max_condition: 1.0e30          # refuse local systems with a larger condition estimate
max_reproduction_error: 1.0e-6  # refuse weights that reproduce their polynomial degree worse
laplacian: corrected           # corrected (exact for quadratics on any stencil) | brookshaw (Eq. 22 as printed)
