"""Computational domains with exact boundaries, and their gmsh triangulations.

- :mod:`~sphpf.geometry.curves`: boundary loops (polygon, circle, spline) and polyline geometry
- :mod:`~sphpf.geometry.domain`: :class:`Domain`, :class:`Mesh` and the size checks
- :mod:`~sphpf.geometry.shapes`: the domain builders
- :mod:`~sphpf.geometry.meshing`: gmsh triangulation

Builders register by name here; adding a geometry is one module (or one builder in
:mod:`~sphpf.geometry.shapes`), one line below and one file in ``conf/geometry/``.
"""

from __future__ import annotations

from collections.abc import Callable

from sphpf.geometry import shapes
from sphpf.geometry.domain import Domain

GEOMETRIES: dict[str, Callable[..., Domain]] = {
    "square": shapes.square,
    "disk": shapes.disk,
    "square_with_hole": shapes.square_with_hole,
    "spline_with_cavity": shapes.spline_with_cavity,
    "bar": shapes.bar,
}
