"""Solvers: time loops that step a model on a discretization, over plain arrays.

- :mod:`sphpf.solvers.sph_pfm`: the SPH-PFM particle stepper (paper Eqs. 37-38); its Numba
  kernels in :mod:`sphpf.solvers.sph_pfm_kernels`, the blocks of its bulk shortcut in
  :mod:`sphpf.solvers.bulk`.
- :mod:`sphpf.solvers.fd`: the finite-difference baseline's grid, fields and step (section 4.3);
  :mod:`sphpf.solvers.fd_loop` its time loop with records.
"""
