"""Figures, drawn from result files (or from a particle set for ``particles``): imported by
the scenes (their ``plot`` functions) and reports, never by numerics.

- :mod:`~sphpf.plots.particles`: domain particles, ghosts and normals (paper Figs. 5-6)
- :mod:`~sphpf.plots.heat`: scene ``heat``'s figures
- :mod:`~sphpf.plots.dendrite`: the dendrite scenes' psi and T
- :mod:`~sphpf.plots.isosurface`: a 3D interface as a shaded isosurface (marching cubes)
"""
