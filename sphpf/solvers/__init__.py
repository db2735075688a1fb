"""Solvers: time loops that step a model on a discretization.

- :mod:`sphpf.solvers.fd`: finite-difference baseline on a uniform grid (paper section 4.3).
"""
