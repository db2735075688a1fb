# The SPH-PFM particle solver (Eqs. 37-38) on the chosen geometry, particles and kernel.
defaults:
  - base_solver
  - _self_
name: sph_pfm
laplacian: 9   # not used by sph_pfm (the kernel family's weights define its Laplacian)
heat_substeps: 1      # heat substeps per phase-field step (1: none; auto: the fewest that let psi step at its own bound, docs: Speed)
weights: float64      # dtype of the streamed pair weights (float32: fewer bytes; sums stay float64)
bulk_tolerance: 1.0e-9  # psi this close to 0 or 1 is set to it after each step, so flat bulk skips the psi sums (0: off; docs: Speed)
integrator: euler     # euler, ssprk2 or ssprk3: the time integrator (Shu-Osher SSP Runge-Kutta; 2 and 3 Euler stages a step)
tolerance: 1.0e-4     # dt=adaptive: the largest error estimate a step may have on psi, T or U (absolute)
stencil: auto         # the 3D phase field on lattice particles: auto (= isotropic_lap4) | plain (the kernel's weights) | isotropic (gradient and Laplacian exact on the harmonic cubics / quartics: O(s^2) error direction-free) | fourth (exact on all cubics / quartics: fourth order) | isotropic_lap4 (the gradient isotropic, the Laplacian fourth order); docs: kr_steady_tip, "In 3D on particles". 2D and heat: plain (auto)
