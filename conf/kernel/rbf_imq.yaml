# RBF with inverse multiquadric basis 1/sqrt(r^2 + (gamma h)^2) (Eq. 41), polynomial augmentation.
# Support radius 2.5 spacings (21 neighbours on a lattice).
defaults:
  - base_kernel
  - _self_
family: rbf_imq
h: 2.5              # support radius in particle spacings
degree: 1          # polynomial augmentation degree: 1 (default, linear) or 2 (quadratic); 0 for none
gamma: ${gamma}      # shape parameter, from the top-level key: kernel=rbf_imq gamma=0.01
max_condition: 1.0e30          # refuse local systems with a larger condition estimate
max_reproduction_error: 1.0e-6  # refuse weights that reproduce their polynomial degree worse
laplacian: corrected           # corrected (exact for quadratics on any stencil) | brookshaw (Eq. 22 as printed)
max_spread: 2.0                # refit Laplacian rows with sum|L_ij|/|L_ii| above this at a 10x less flat gamma (null: off)
refit_steps: 2                 # at most this many 10x steps
