# MLS with the cubic spline weight (Eq. 67), derivatives by Eq. 79.
# Support radius 2.5 spacings: 21 neighbours on a lattice, enough for the quadratic basis.
defaults:
  - base_kernel
  - _self_
family: mls_s3
h: 2.5              # support radius in particle spacings
degree: 2          # polynomial basis degree: 2 (default, quadratic) or 1 (linear)
max_condition: 1.0e30          # refuse local systems with a larger condition estimate
max_reproduction_error: 1.0e-6  # refuse weights that reproduce their polynomial degree worse
laplacian: corrected           # corrected (exact for quadratics on any stencil) | brookshaw (Eq. 22 as printed)
