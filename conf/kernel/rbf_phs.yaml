# RBF-FD with the polyharmonic spline r^power (no shape parameter) augmented with the
# polynomials of `degree` (Flyer, Fornberg, Barnett and Bayona 2016): the gradient's error is
# O(spacing^degree). Support radius 3 spacings: 29 neighbours on a lattice, about twice (at least
# twice, kernel.h is checked) the 10 terms of the cubic basis, and 11 at a corner of scene=peaks.
defaults:
  - base_kernel
  - _self_
family: rbf_phs
h: 3.0              # support radius in particle spacings (degree 4: 3.2 or more, 37 neighbours)
degree: 3          # polynomial augmentation degree: 2, 3 (default) or 4; r^7 needs >= 3
power: 3           # the spline r^power: 3 (default), 5 or 7
max_condition: 1.0e30          # refuse local systems with a larger condition estimate
max_reproduction_error: 1.0e-6  # refuse weights that reproduce their polynomial degree worse
laplacian: corrected           # corrected (exact for quadratics on any stencil) | brookshaw (Eq. 22 as printed)
