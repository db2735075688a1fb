"""Computational domains with exact boundaries, and their gmsh triangulations.

- :mod:`~sphpf.geometry.curves`: boundary loops (polygon, circle, spline) and polyline geometry
- :mod:`~sphpf.geometry.domain`: :class:`Domain`, :class:`Mesh` and the size checks
- :mod:`~sphpf.geometry.shapes`: the 2D (and 1D) domain builders
- :mod:`~sphpf.geometry.solids`: the 3D domain builders, their walls and schemas
- :mod:`~sphpf.geometry.meshing`: gmsh triangulation (tetrahedra in 3D)

Builders register by name here; adding a geometry is one module (or one builder in
:mod:`~sphpf.geometry.shapes`), one line below and one file in ``conf/geometry/``.
"""

from __future__ import annotations

from collections.abc import Callable

from sphpf.geometry import shapes, solids
from sphpf.geometry.domain import Domain

GEOMETRIES: dict[str, Callable[..., Domain]] = {
    "square": shapes.square,
    "disk": shapes.disk,
    "square_with_hole": shapes.square_with_hole,
    "spline_with_cavity": shapes.spline_with_cavity,
    "bar": shapes.bar,
    **solids.SOLIDS,
}


def dimension(name: str) -> int:
    """The dimension of the geometry registered as ``name``, without building it."""
    return 3 if name in solids.SOLIDS else 1 if name == "bar" else 2
