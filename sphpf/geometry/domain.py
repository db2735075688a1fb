"""The computational domain and its triangulation as plain data, and the size checks.

A :class:`Domain` is a plain description of a region: its closed boundary loops (outer loop
counter-clockwise, holes clockwise, :class:`sphpf.geometry.curves.Loop`), an exact
membership test and the numbers the checks need (area, smallest feature). A :class:`Mesh`
is a triangulation with node indices (:func:`sphpf.geometry.meshing.mesh` builds one).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from sphpf import ConfigError
from sphpf.geometry.curves import Loop, distance_to_polylines, resample

# A mesh or particle spacing must put at least this many elements across the smallest
# feature of a domain (its narrowest loop or the gap between two loops).
MIN_ELEMENTS_ACROSS = 4


@dataclass(frozen=True, eq=False)
class Domain:
    """A computational domain.

    Attributes
    ----------
    name : str
        The registry name it was built by.
    dim : int
        1 (bar), 2 or 3 (:mod:`sphpf.geometry.solids`).
    bbox : (2, dim) float64
        Lower corner (row 0) and upper corner (row 1) of the bounding box.
    loops : tuple of Loop
        2D only: the outer loop (counter-clockwise) then the holes (clockwise); empty in 1D,
        where the boundary is the two ends ``bbox[:, 0]``.
    area : float
        Exact area (length in 1D, volume in 3D). For splines it is the area of the fine
        polyline, which differs from the curve's by about 1e-6 relative.
    feature_size : float
        Smallest width that must be resolved: the minimum over loops of ``4 area /
        perimeter`` (the diameter of a circle, the side of a square) and of the gaps between
        loops; in 1D the length.
    inside : callable
        Exact membership of ``(n, dim)`` points, boundary included; use :meth:`contains`.
    walls : tuple of sphpf.geometry.solids.Wall
        3D only: the smooth pieces of the boundary (face planes, spheres).
    signed_distance : callable or None
        3D only: exact signed distance of ``(n, 3)`` points to the boundary, negative inside.
    surface : callable or None
        3D only: ``surface(spacing)``, points on the boundary about ``spacing`` apart.
    symmetry : tuple of int
        3D only: the walls that are symmetry planes (``octant``), not physical walls.
    """

    name: str
    dim: int
    bbox: np.ndarray
    loops: tuple[Loop, ...]
    area: float
    feature_size: float
    inside: Callable[[np.ndarray], np.ndarray]
    walls: tuple = field(default=())
    signed_distance: Callable[[np.ndarray], np.ndarray] | None = None
    surface: Callable[[float], np.ndarray] | None = None
    symmetry: tuple[int, ...] = ()

    @property
    def boundary(self) -> tuple[np.ndarray, ...]:
        """The closed boundary polylines (outer counter-clockwise, holes clockwise)."""
        return tuple(loop.polyline for loop in self.loops)

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Whether each point lies in the closed domain.

        Parameters
        ----------
        points : (n, dim) or, in 1D, (n,) array

        Returns
        -------
        (n,) bool
        """
        return self.inside(_as_points(points, self.dim))

    def distance_to_boundary(self, points: np.ndarray) -> np.ndarray:
        """Unsigned distance from each point to the boundary (to the fine polyline in 2D).

        Parameters
        ----------
        points : (n, dim) or, in 1D, (n,) array

        Returns
        -------
        (n,) float64
        """
        points = _as_points(points, self.dim)
        if self.dim == 1:
            return np.abs(points - self.bbox[:, 0][None, :]).min(axis=1)
        if self.dim == 3:
            return np.abs(self.signed_distance(points))
        return distance_to_polylines(points, self.boundary)


@dataclass(frozen=True, eq=False)
class Mesh:
    """A triangulation (a 1D mesh for the bar, tetrahedra in 3D) with node indices, not
    gmsh tags.

    Attributes
    ----------
    nodes : (n, dim) float64
        Vertex coordinates.
    triangles : (m, 3) int64
        Counter-clockwise vertex indices of the triangles; ``(0, 3)`` for a 1D mesh; in 3D
        the boundary triangles.
    segments : (s, 2) int64
        The 2-node line elements: the cells of a 1D mesh, the boundary edges of a 2D one.
    boundary_nodes : (k,) int64
        Sorted indices of the nodes on the domain boundary.
    mesh_size : float
        The target element size the mesh was generated with.
    tetrahedra : (t, 4) int64
        3D: the cells, positively oriented; ``(0, 4)`` in 1D and 2D.
    """

    nodes: np.ndarray
    triangles: np.ndarray
    segments: np.ndarray
    boundary_nodes: np.ndarray
    mesh_size: float
    tetrahedra: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), dtype=np.int64))

    @property
    def dim(self) -> int:
        return int(self.nodes.shape[1])


def check_size(domain: Domain, size: float, name: str) -> None:
    """Refuse a non-positive size or one too coarse to resolve the domain.

    Parameters
    ----------
    domain : Domain
    size : float
        A mesh size or particle spacing.
    name : str
        The parameter's name, for the message.

    Raises
    ------
    ValueError
        When ``size <= 0`` or fewer than :data:`MIN_ELEMENTS_ACROSS` sizes span
        ``domain.feature_size``.
    """
    require_positive(size, name)
    largest = domain.feature_size / MIN_ELEMENTS_ACROSS
    if size > largest:
        raise ConfigError(
            f"{name}={size} is too coarse for domain '{domain.name}': at least "
            f"{MIN_ELEMENTS_ACROSS} elements must span its smallest feature "
            f"({domain.feature_size:.4g}); use {name} <= {largest:.4g}"
        )


def sample_boundary(domain: Domain, spacing: float) -> np.ndarray:
    """Points on the boundary curves about ``spacing`` apart (boundary particles).

    Each smooth piece of a loop (a polygon edge, a whole circle or spline) gets equally
    spaced points in arc length, so polygon corners are points. In 1D the boundary is the two
    ends.

    Parameters
    ----------
    domain : Domain
    spacing : float
        Target distance between consecutive points (> 0).

    Returns
    -------
    (k, dim) float64
        Loop by loop, in each loop's orientation.
    """
    require_positive(spacing, "spacing")
    if domain.dim == 1:
        return domain.bbox.copy()
    if domain.dim == 3:
        return domain.surface(spacing)
    points = []
    for loop in domain.loops:
        n = len(loop.polyline)
        # Pieces run corner to corner; a smooth loop is one piece from its first sample round.
        breaks = loop.corners if len(loop.corners) else np.zeros(1, dtype=np.int64)
        for k, start in enumerate(breaks):
            stop = breaks[k + 1] if k + 1 < len(breaks) else breaks[0] + n
            points.append(resample(loop.polyline[np.arange(start, stop + 1) % n], spacing))
    return np.vstack(points)


def require_positive(value: float, name: str) -> None:
    if not (np.isfinite(value) and value > 0):
        raise ConfigError(f"{name} must be a positive number, got {value}")


def _as_points(points: np.ndarray, dim: int) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64)
    if dim == 1 and points.ndim == 1:
        points = points[:, None]
    if points.ndim != 2 or points.shape[1] != dim:
        raise ValueError(f"points must be an (n, {dim}) array, got shape {points.shape}")
    return points
