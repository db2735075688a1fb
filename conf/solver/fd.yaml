# The finite-difference baseline (paper section 4.3) on a cell-centred grid of spacing
# particles.spacing over the square geometry; zero flux by mirrored cells.
defaults:
  - base_solver
  - _self_
name: fd
laplacian: 9   # 9: isotropic 9-point stencil; 5: the 5-point one (refused at dx 0.02, dt 1e-4)
integrator: euler     # euler, ssprk2 or ssprk3 (the same integrators as solver=sph_pfm)
tolerance: 1.0e-4     # dt=adaptive: the largest error estimate a step may have on psi, T or U (absolute)
