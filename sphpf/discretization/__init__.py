"""The particle discretization of a run: domain -> particles -> ghosts -> interpolants ->
operators, built from the geometry, particles, kernel and boundary keys alone (never from the
model or the scene's initial fields, so one discretization serves a sweep over model values).

- :mod:`~sphpf.discretization.components`: each component from its config keys
- :mod:`~sphpf.discretization.refit`: oscillating near-flat RBF Laplacian rows refitted
- :mod:`~sphpf.discretization.build`: :func:`~sphpf.discretization.build.discretize`, the whole
"""
