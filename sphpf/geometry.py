"""Computational domains with exact boundaries, and their gmsh triangulations.

A :class:`Domain` is a plain description of a region: its closed boundary loops (outer loop
counter-clockwise, holes clockwise), each finely sampled from the exact curve, an exact
membership test and the numbers the checks need (area, smallest feature). Builders register
by name in :data:`GEOMETRIES`:

- ``square``: ``[x0, x0 + length]^2``, default ``[0, 6]^2`` (the paper's dendrite box).
- ``disk``: a disk of radius 3 centred in the same box.
- ``square_with_hole``: the 6 x 6 square with a central circular obstacle of radius 0.5
  (paper Fig. 26).
- ``spline_with_cavity``: a closed spline outline with an irregular spline cavity inside
  (paper Figs. 30-31).
- ``bar``: the 1D interval ``[0, length]`` of the paper's Eqs. (96)-(98), default ``L = 50``.

:func:`mesh` triangulates a domain with gmsh (imported lazily: only meshing needs it), which
gives the paper's mesh-vertex particles (Fig. 7b) and the triangles whose Gauss points are
the refinement particles (Fig. 7c).

Splines are periodic cubic interpolants through the control points (chord-length
parameter); gmsh receives each span as its exact cubic Bezier curve, so the meshed curve,
the fine polyline and the membership test describe the same curve.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numba
import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial import cKDTree

from sphpf import ConfigError

# A mesh or particle spacing must put at least this many elements across the smallest
# feature of a domain (its narrowest loop or the gap between two loops).
MIN_ELEMENTS_ACROSS = 4

# Fine sampling of the exact curves: chords of a circle sampled this finely deviate from it
# by r (1 - cos(pi / n)) ~ 4e-6 r; a spline span of length ~2 deviates by ~1e-5.
SAMPLES_PER_CIRCLE = 2048
SAMPLES_PER_EDGE = 256
SAMPLES_PER_SPLINE_SPAN = 128

# Default spline outline and cavity in the 6 x 6 box (paper Figs. 30-31 show such a shape;
# its control points are not printed, so these are ours): samples of the polar curves
# r = 2.45 + 0.3 cos(3t + 0.5) + 0.15 sin(5t + 1) about (3, 3) and
# r = 0.8 + 0.15 cos(2t + 0.3) + 0.08 sin(3t) about (3.1, 2.9), rounded. The outline is
# star-shaped about the box centre; the cavity has a concave side; curvature radii >= 0.3.
DEFAULT_OUTLINE = (
    (5.84, 3.0), (4.94, 4.12), (4.09, 4.89), (3.0, 5.67), (1.71, 5.23), (0.87, 4.23),
    (0.94, 3.0), (0.69, 1.67), (1.64, 0.64), (3.0, 0.77), (4.16, 0.99), (5.12, 1.78),
)  # fmt: skip
DEFAULT_CAVITY = (
    (4.04, 2.9), (3.75, 3.45), (3.2, 3.47), (2.72, 3.56), (2.15, 3.24), (2.34, 2.62),
    (2.76, 2.3), (3.23, 2.16), (3.71, 2.39),
)  # fmt: skip


@dataclass(frozen=True, eq=False)
class Loop:
    """One closed boundary curve of a 2D domain.

    Attributes
    ----------
    kind : str
        ``"polygon"``, ``"circle"`` or ``"spline"``.
    points : (c, 2) float64
        Polygon corners or spline control points, in the loop's orientation; for a circle the
        centre, as one row.
    radius : float
        Circle radius; 0 for the other kinds.
    polyline : (p, 2) float64
        The exact curve sampled finely, in the loop's orientation; the last point joins the
        first (it is not repeated).
    corners : (k,) int64
        Indices into ``polyline`` of the corners (polygon vertices); empty for smooth curves.
        Boundary particles keep them so that a corner is a particle.
    """

    kind: str
    points: np.ndarray
    radius: float
    polyline: np.ndarray
    corners: np.ndarray

    @property
    def signed_area(self) -> float:
        """Shoelace area of the polyline: positive for counter-clockwise loops."""
        return _signed_area(self.polyline)

    @property
    def perimeter(self) -> float:
        """Length of the closed polyline."""
        return float(
            np.linalg.norm(np.roll(self.polyline, -1, axis=0) - self.polyline, axis=1).sum()
        )


@dataclass(frozen=True, eq=False)
class Domain:
    """A computational domain.

    Attributes
    ----------
    name : str
        The registry name it was built by.
    dim : int
        1 (bar) or 2.
    bbox : (2, dim) float64
        Lower corner (row 0) and upper corner (row 1) of the bounding box.
    loops : tuple of Loop
        2D only: the outer loop (counter-clockwise) then the holes (clockwise); empty in 1D,
        where the boundary is the two ends ``bbox[:, 0]``.
    area : float
        Exact area (length in 1D). For splines it is the area of the fine polyline, which
        differs from the curve's by about 1e-6 relative.
    feature_size : float
        Smallest width that must be resolved: the minimum over loops of ``4 area /
        perimeter`` (the diameter of a circle, the side of a square) and of the gaps between
        loops; in 1D the length.
    inside : callable
        Exact membership of ``(n, dim)`` points, boundary included; use :meth:`contains`.
    """

    name: str
    dim: int
    bbox: np.ndarray
    loops: tuple[Loop, ...]
    area: float
    feature_size: float
    inside: Callable[[np.ndarray], np.ndarray]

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
        return _distance_to_polylines(points, self.boundary)


@dataclass(frozen=True, eq=False)
class Mesh:
    """A triangulation (or, for the bar, a 1D mesh) with node indices, not gmsh tags.

    Attributes
    ----------
    nodes : (n, dim) float64
        Vertex coordinates.
    triangles : (m, 3) int64
        Counter-clockwise vertex indices of the triangles; ``(0, 3)`` for a 1D mesh.
    segments : (s, 2) int64
        The 2-node line elements: the cells of a 1D mesh, the boundary edges of a 2D one.
    boundary_nodes : (k,) int64
        Sorted indices of the nodes on the domain boundary.
    mesh_size : float
        The target element size the mesh was generated with.
    """

    nodes: np.ndarray
    triangles: np.ndarray
    segments: np.ndarray
    boundary_nodes: np.ndarray
    mesh_size: float

    @property
    def dim(self) -> int:
        return int(self.nodes.shape[1])


GEOMETRIES: dict[str, Callable[..., Domain]] = {}


def register(name: str) -> Callable[[Callable[..., Domain]], Callable[..., Domain]]:
    """Register a domain builder in :data:`GEOMETRIES` under ``name``."""

    def add(builder: Callable[..., Domain]) -> Callable[..., Domain]:
        GEOMETRIES[name] = builder
        return builder

    return add


# --------------------------------------------------------------------------- builders


@register("square")
def square(length: float = 6.0, origin: Sequence[float] = (0.0, 0.0)) -> Domain:
    """The square ``[x0, x0 + length] x [y0, y0 + length]``.

    Parameters
    ----------
    length : float
        Side length (> 0).
    origin : (2,) sequence
        Lower-left corner ``(x0, y0)``.
    """
    _require_positive(length, "length")
    x0, y0 = _as_pair(origin, "origin")
    corners = np.array([[x0, y0], [x0 + length, y0], [x0 + length, y0 + length], [x0, y0 + length]])
    outer = _polygon_loop(corners)

    def inside(p: np.ndarray) -> np.ndarray:
        return (
            (p[:, 0] >= x0) & (p[:, 0] <= x0 + length) & (p[:, 1] >= y0) & (p[:, 1] <= y0 + length)
        )

    return Domain(
        name="square",
        dim=2,
        bbox=np.array([[x0, y0], [x0 + length, y0 + length]]),
        loops=(outer,),
        area=float(length**2),
        feature_size=float(length),
        inside=inside,
    )


@register("disk")
def disk(radius: float = 3.0, centre: Sequence[float] = (3.0, 3.0)) -> Domain:
    """The closed disk ``|x - centre| <= radius``.

    Parameters
    ----------
    radius : float
        Radius (> 0).
    centre : (2,) sequence
        Centre.
    """
    _require_positive(radius, "radius")
    c = np.array(_as_pair(centre, "centre"))
    outer = _circle_loop(c, radius, clockwise=False)

    def inside(p: np.ndarray) -> np.ndarray:
        return np.sum((p - c) ** 2, axis=1) <= radius**2

    return Domain(
        name="disk",
        dim=2,
        bbox=np.array([c - radius, c + radius]),
        loops=(outer,),
        area=float(np.pi * radius**2),
        feature_size=float(2 * radius),
        inside=inside,
    )


@register("square_with_hole")
def square_with_hole(
    length: float = 6.0,
    origin: Sequence[float] = (0.0, 0.0),
    hole_radius: float = 0.5,
    hole_centre: Sequence[float] | None = None,
) -> Domain:
    """A square with a circular obstacle (paper Fig. 26: 6 x 6, central hole of radius 0.5).

    Parameters
    ----------
    length : float
        Side of the square (> 0).
    origin : (2,) sequence
        Lower-left corner of the square.
    hole_radius : float
        Radius of the hole (> 0).
    hole_centre : (2,) sequence or None
        Centre of the hole; None puts it at the centre of the square. The hole must lie
        strictly inside the square.
    """
    _require_positive(length, "length")
    _require_positive(hole_radius, "hole_radius")
    x0, y0 = _as_pair(origin, "origin")
    if hole_centre is None:
        hole_centre = (x0 + length / 2, y0 + length / 2)
    c = np.array(_as_pair(hole_centre, "hole_centre"))
    # The smallest distance from the hole's rim to a side; <= 0 means it touches or leaves.
    gap = min(c[0] - x0, x0 + length - c[0], c[1] - y0, y0 + length - c[1]) - hole_radius
    if not gap > 0:
        raise ConfigError(
            f"hole_centre={tuple(c.tolist())}, hole_radius={hole_radius}: the hole must lie "
            f"strictly inside the square [{x0}, {x0 + length}] x [{y0}, {y0 + length}]"
        )
    corners = np.array([[x0, y0], [x0 + length, y0], [x0 + length, y0 + length], [x0, y0 + length]])
    outer = _polygon_loop(corners)
    hole = _circle_loop(c, hole_radius, clockwise=True)

    def inside(p: np.ndarray) -> np.ndarray:
        in_square = (p[:, 0] >= x0) & (p[:, 0] <= x0 + length)
        in_square &= (p[:, 1] >= y0) & (p[:, 1] <= y0 + length)
        return in_square & (np.sum((p - c) ** 2, axis=1) >= hole_radius**2)

    return Domain(
        name="square_with_hole",
        dim=2,
        bbox=np.array([[x0, y0], [x0 + length, y0 + length]]),
        loops=(outer, hole),
        area=float(length**2 - np.pi * hole_radius**2),
        feature_size=float(min(2 * hole_radius, gap)),
        inside=inside,
    )


@register("spline_with_cavity")
def spline_with_cavity(
    outline: Sequence[Sequence[float]] = DEFAULT_OUTLINE,
    cavity: Sequence[Sequence[float]] | None = DEFAULT_CAVITY,
) -> Domain:
    """A closed spline outline with an irregular spline cavity inside (paper Figs. 30-31).

    Each curve is the periodic cubic spline through its control points (chord-length
    parameter), in either orientation: it is reoriented (outline counter-clockwise, cavity
    clockwise).

    Parameters
    ----------
    outline : (c, 2) sequence
        Control points of the outer curve (at least 3, not all on one line, the curve must not
        cross itself).
    cavity : (c, 2) sequence or None
        Control points of the cavity curve, strictly inside the outline; None for no cavity.
    """
    outer = _spline_loop(_control_points(outline, "outline"), clockwise=False, name="outline")
    loops = [outer]
    if cavity is not None:
        hole = _spline_loop(_control_points(cavity, "cavity"), clockwise=True, name="cavity")
        inside_outer = _points_in_polylines(hole.polyline, (outer.polyline,))
        if not inside_outer.all() or _polylines_cross(hole.polyline, outer.polyline):
            raise ConfigError("cavity: the cavity curve must lie strictly inside the outline curve")
        loops.append(hole)
    polylines = tuple(loop.polyline for loop in loops)

    def inside(p: np.ndarray) -> np.ndarray:
        # Even-odd rule over all loops: inside the outline and outside the cavity.
        return _points_in_polylines(p, polylines)

    widths = [4 * abs(loop.signed_area) / loop.perimeter for loop in loops]
    if len(loops) == 2:
        widths.append(float(_distance_to_polylines(loops[1].polyline, (loops[0].polyline,)).min()))
    return Domain(
        name="spline_with_cavity",
        dim=2,
        bbox=np.array([outer.polyline.min(axis=0), outer.polyline.max(axis=0)]),
        loops=tuple(loops),
        area=float(sum(loop.signed_area for loop in loops)),  # holes are clockwise: negative
        feature_size=float(min(widths)),
        inside=inside,
    )


@register("bar")
def bar(length: float = 50.0) -> Domain:
    """The 1D bar ``[0, length]`` (paper Eqs. 96-98 use ``L = 50``).

    Parameters
    ----------
    length : float
        Length (> 0).
    """
    _require_positive(length, "length")

    def inside(p: np.ndarray) -> np.ndarray:
        return (p[:, 0] >= 0.0) & (p[:, 0] <= length)

    return Domain(
        name="bar",
        dim=1,
        bbox=np.array([[0.0], [float(length)]]),
        loops=(),
        area=float(length),
        feature_size=float(length),
        inside=inside,
    )


# --------------------------------------------------------------------------- boundary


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
    _require_positive(size, name)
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
    _require_positive(spacing, "spacing")
    if domain.dim == 1:
        return domain.bbox.copy()
    points = []
    for loop in domain.loops:
        n = len(loop.polyline)
        # Pieces run corner to corner; a smooth loop is one piece from its first sample round.
        breaks = loop.corners if len(loop.corners) else np.zeros(1, dtype=np.int64)
        for k, start in enumerate(breaks):
            stop = breaks[k + 1] if k + 1 < len(breaks) else breaks[0] + n
            points.append(_resample(loop.polyline[np.arange(start, stop + 1) % n], spacing))
    return np.vstack(points)


# --------------------------------------------------------------------------- meshing


def mesh(domain: Domain, mesh_size: float, structured: bool = False) -> Mesh:
    """Triangulate a domain with gmsh (headless).

    Parameters
    ----------
    domain : Domain
    mesh_size : float
        Target element size (> 0, at most ``domain.feature_size / 4``).
    structured : bool
        True for a transfinite (structured, alternating-diagonal) mesh; only for a square.

    Returns
    -------
    Mesh
        For the 1D bar: its nodes as ``(n, 1)`` and its segments.

    Raises
    ------
    ValueError
        For a bad ``mesh_size`` or a ``structured`` request on a domain other than a square.
    ImportError
        When gmsh cannot be imported (the message names the system packages it needs).
    """
    check_size(domain, mesh_size, "mesh_size")
    if structured and domain.name != "square":
        raise ConfigError(
            f"structured=True is only available for the square, not for '{domain.name}'"
        )
    gmsh = _import_gmsh()
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        # One uniform size everywhere: the particle spacing is the mesh size.
        gmsh.option.setNumber("Mesh.MeshSizeMin", mesh_size)
        gmsh.option.setNumber("Mesh.MeshSizeMax", mesh_size)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.option.setNumber("Mesh.Algorithm", 6)  # Frontal-Delaunay: well-shaped triangles
        gmsh.model.add(domain.name)
        if domain.dim == 1:
            return _mesh_bar(gmsh, domain, mesh_size)
        return _mesh_surface(gmsh, domain, mesh_size, structured)
    finally:
        gmsh.finalize()


def _import_gmsh():
    try:
        import gmsh
    except (ImportError, OSError) as error:  # the wheel links system GL/X libraries
        raise ImportError(
            "gmsh could not be imported (" + str(error) + "). Its wheel needs system libraries; "
            "on Debian/Ubuntu: apt-get install -y libglu1-mesa libgl1 libxcursor1 libxft2 "
            "libxinerama1 libfontconfig1 libx11-6"
        ) from error
    return gmsh


def _mesh_bar(gmsh, domain: Domain, mesh_size: float) -> Mesh:
    length = float(domain.bbox[1, 0])
    start = gmsh.model.geo.addPoint(0.0, 0.0, 0.0)
    end = gmsh.model.geo.addPoint(length, 0.0, 0.0)
    line = gmsh.model.geo.addLine(start, end)
    gmsh.model.geo.synchronize()
    gmsh.model.mesh.setTransfiniteCurve(line, int(round(length / mesh_size)) + 1)
    gmsh.model.mesh.generate(1)
    nodes, index_of_tag = _nodes(gmsh)
    segments = index_of_tag[gmsh.model.mesh.getElementsByType(1)[1]].reshape(-1, 2)
    nodes, segments = _compress(nodes[:, :1], segments)
    # The ends of a bar are the nodes that belong to one segment only.
    counts = np.bincount(segments.ravel(), minlength=len(nodes))
    return Mesh(
        nodes=nodes,
        triangles=np.zeros((0, 3), dtype=np.int64),
        segments=segments,
        boundary_nodes=np.flatnonzero(counts == 1).astype(np.int64),
        mesh_size=float(mesh_size),
    )


def _mesh_surface(gmsh, domain: Domain, mesh_size: float, structured: bool) -> Mesh:
    geo = gmsh.model.geo
    curve_loops = []
    outer_curves = []
    for loop in domain.loops:
        curves = _add_loop_curves(geo, loop)
        outer_curves = outer_curves or curves
        curve_loops.append(geo.addCurveLoop(curves))
    surface = geo.addPlaneSurface(curve_loops)
    geo.synchronize()
    if structured:
        nodes_per_side = int(round(domain.feature_size / mesh_size)) + 1
        for curve in outer_curves:
            gmsh.model.mesh.setTransfiniteCurve(curve, nodes_per_side)
        gmsh.model.mesh.setTransfiniteSurface(surface, "Alternate")
    gmsh.model.mesh.generate(2)
    nodes, index_of_tag = _nodes(gmsh)
    triangles = index_of_tag[gmsh.model.mesh.getElementsByType(2)[1]].reshape(-1, 3)
    segments = index_of_tag[gmsh.model.mesh.getElementsByType(1)[1]].reshape(-1, 2)
    if len(triangles) == 0:
        raise ConfigError(f"mesh_size={mesh_size}: gmsh produced no triangles for '{domain.name}'")
    # Geometric points (circle centres, Bezier control points) are nodes of no triangle.
    nodes, triangles, segments = _compress(nodes[:, :2], triangles, segments)
    first, second, third = (nodes[triangles[:, k]] for k in range(3))
    twice_area = _cross2(second - first, third - first)
    clockwise = twice_area < 0
    triangles[clockwise] = triangles[clockwise][:, [0, 2, 1]]
    return Mesh(
        nodes=nodes,
        triangles=triangles,
        segments=segments,
        boundary_nodes=np.unique(segments),
        mesh_size=float(mesh_size),
    )


def _add_loop_curves(geo, loop: Loop) -> list[int]:
    """Add one loop's exact curves to gmsh's built-in kernel; return the curve tags in order."""
    if loop.kind == "polygon":
        points = [geo.addPoint(x, y, 0.0) for x, y in loop.points]
        return [geo.addLine(points[k], points[(k + 1) % len(points)]) for k in range(len(points))]
    if loop.kind == "circle":
        (cx, cy), r = loop.points[0], loop.radius
        centre = geo.addPoint(cx, cy, 0.0)
        # The built-in kernel's arcs must span less than pi: four quarter arcs.
        rim = [
            geo.addPoint(cx + r * np.cos(a), cy + r * np.sin(a), 0.0)
            for a in np.arange(4) * np.pi / 2
        ]
        return [geo.addCircleArc(rim[k], centre, rim[(k + 1) % 4]) for k in range(4)]
    if loop.kind == "spline":
        beziers = _bezier_spans(loop.points)
        ends = [geo.addPoint(x, y, 0.0) for x, y in beziers[:, 0]]
        curves = []
        for k, span in enumerate(beziers):
            handles = [geo.addPoint(x, y, 0.0) for x, y in span[1:3]]
            curves.append(geo.addBezier([ends[k], *handles, ends[(k + 1) % len(ends)]]))
        return curves
    raise ValueError(f"unknown loop kind {loop.kind!r}")


def _nodes(gmsh) -> tuple[np.ndarray, np.ndarray]:
    """All mesh nodes and a lookup array from gmsh node tag to row index (tags are not indices)."""
    tags, coords, _ = gmsh.model.mesh.getNodes()
    tags = tags.astype(np.int64)
    index_of_tag = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    index_of_tag[tags] = np.arange(len(tags))
    return coords.reshape(-1, 3), index_of_tag


def _compress(nodes: np.ndarray, cells: np.ndarray, *others: np.ndarray):
    """Keep only the nodes ``cells`` uses; renumber ``cells`` and ``others`` to match."""
    used = np.unique(cells)
    new_index = np.full(len(nodes), -1, dtype=np.int64)
    new_index[used] = np.arange(len(used))
    return (np.ascontiguousarray(nodes[used], dtype=np.float64), new_index[cells]) + tuple(
        new_index[o] for o in others
    )


# --------------------------------------------------------------------------- curves


def _polygon_loop(corners: np.ndarray) -> Loop:
    """A counter-clockwise polygon; each edge sampled at SAMPLES_PER_EDGE points."""
    if _signed_area(corners) < 0:
        corners = corners[::-1]
    t = np.arange(SAMPLES_PER_EDGE) / SAMPLES_PER_EDGE
    following = np.roll(corners, -1, axis=0)
    polyline = (corners[:, None, :] + t[None, :, None] * (following - corners)[:, None, :]).reshape(
        -1, 2
    )
    return Loop(
        kind="polygon",
        points=np.ascontiguousarray(corners, dtype=np.float64),
        radius=0.0,
        polyline=polyline,
        corners=np.arange(len(corners), dtype=np.int64) * SAMPLES_PER_EDGE,
    )


def _circle_loop(centre: np.ndarray, radius: float, clockwise: bool) -> Loop:
    angles = 2 * np.pi * np.arange(SAMPLES_PER_CIRCLE) / SAMPLES_PER_CIRCLE
    if clockwise:
        angles = -angles
    polyline = centre + radius * np.column_stack([np.cos(angles), np.sin(angles)])
    return Loop(
        kind="circle",
        points=np.asarray(centre, dtype=np.float64).reshape(1, 2),
        radius=float(radius),
        polyline=polyline,
        corners=np.zeros(0, dtype=np.int64),
    )


def _periodic_spline(control_points: np.ndarray) -> tuple[CubicSpline, np.ndarray]:
    """The periodic cubic spline through the points, chord-length parameter; and its knots."""
    closed = np.vstack([control_points, control_points[:1]])
    knots = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))])
    return CubicSpline(knots, closed, bc_type="periodic"), knots


def _spline_polyline(control_points: np.ndarray) -> np.ndarray:
    spline, knots = _periodic_spline(control_points)
    fraction = np.arange(SAMPLES_PER_SPLINE_SPAN) / SAMPLES_PER_SPLINE_SPAN
    t = (knots[:-1, None] + fraction[None, :] * np.diff(knots)[:, None]).ravel()
    return spline(t)


def _bezier_spans(control_points: np.ndarray) -> np.ndarray:
    """Each span of the spline as its exact cubic Bezier control polygon, ``(spans, 4, 2)``."""
    spline, knots = _periodic_spline(control_points)
    h = np.diff(knots)[:, None]
    start, end = spline(knots[:-1]), spline(knots[1:])
    slope = spline.derivative()
    return np.stack(
        [start, start + h / 3 * slope(knots[:-1]), end - h / 3 * slope(knots[1:]), end], axis=1
    )


def _spline_loop(control_points: np.ndarray, clockwise: bool, name: str) -> Loop:
    polyline = _spline_polyline(control_points)
    area = _signed_area(polyline)
    scale = np.ptp(control_points, axis=0).max()
    if not abs(area) > 1e-9 * scale**2:
        raise ConfigError(f"{name}: the spline encloses no area (empty domain)")
    if (area < 0) != clockwise:
        control_points = control_points[::-1]
        polyline = _spline_polyline(control_points)
    if _polyline_self_intersects(polyline):
        raise ConfigError(f"{name}: the spline curve crosses itself")
    return Loop(
        kind="spline",
        points=np.ascontiguousarray(control_points, dtype=np.float64),
        radius=0.0,
        polyline=polyline,
        corners=np.zeros(0, dtype=np.int64),
    )


def _resample(piece: np.ndarray, spacing: float) -> np.ndarray:
    """Equally spaced points in arc length along an open polyline, its last point left out."""
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(piece, axis=0), axis=1))])
    count = max(1, int(round(arc[-1] / spacing)))
    s = arc[-1] * np.arange(count) / count
    return np.column_stack([np.interp(s, arc, piece[:, k]) for k in range(piece.shape[1])])


# --------------------------------------------------------------------------- polyline geometry


def _signed_area(polyline: np.ndarray) -> float:
    x, y = polyline[:, 0], polyline[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _segments(polyline: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return polyline, np.roll(polyline, -1, axis=0)


def _cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _proper_crossings(a0, a1, b0, b1) -> np.ndarray:
    """Pairwise: does segment ``a0[i]a1[i]`` cross segment ``b0[j]b1[j]`` (strictly)?"""
    da, db = (a1 - a0)[:, None, :], (b1 - b0)[None, :, :]
    side_b0 = _cross2(da, b0[None, :, :] - a0[:, None, :])
    side_b1 = _cross2(da, b1[None, :, :] - a0[:, None, :])
    side_a0 = _cross2(db, a0[:, None, :] - b0[None, :, :])
    side_a1 = _cross2(db, a1[:, None, :] - b0[None, :, :])
    return (side_b0 * side_b1 < 0) & (side_a0 * side_a1 < 0)


def _polylines_cross(first: np.ndarray, second: np.ndarray) -> bool:
    return bool(_proper_crossings(*_segments(first), *_segments(second)).any())


def _polyline_self_intersects(polyline: np.ndarray) -> bool:
    crossings = _proper_crossings(*_segments(polyline), *_segments(polyline))
    n = len(polyline)
    i, j = np.nonzero(crossings)
    # Neighbouring segments share an end point; only non-neighbours count.
    apart = (np.abs(i - j) > 1) & (np.abs(i - j) < n - 1)
    return bool(apart.any())


def _points_in_polylines(points: np.ndarray, polylines: Sequence[np.ndarray]) -> np.ndarray:
    """Even-odd rule over all closed polylines (crossing number of a ray towards +x)."""
    starts = np.vstack([p for p in polylines])
    ends = np.vstack([np.roll(p, -1, axis=0) for p in polylines])
    return _crossing_parity(np.ascontiguousarray(points, dtype=np.float64), starts, ends)


@numba.njit(cache=True)
def _crossing_parity(points, starts, ends):
    # A hot loop: every point against every fine boundary segment.
    inside = np.zeros(points.shape[0], dtype=np.bool_)
    for i in range(points.shape[0]):
        px, py = points[i, 0], points[i, 1]
        odd = False
        for k in range(starts.shape[0]):
            ax, ay, bx, by = starts[k, 0], starts[k, 1], ends[k, 0], ends[k, 1]
            if (ay > py) != (by > py):
                x_cross = ax + (py - ay) * (bx - ax) / (by - ay)
                if px < x_cross:
                    odd = not odd
        inside[i] = odd
    return inside


def _distance_to_polylines(points: np.ndarray, polylines: Sequence[np.ndarray]) -> np.ndarray:
    """Distance to the nearest of the closed polylines: the nearest vertex's two segments."""
    vertices = np.vstack(polylines)
    offsets = np.cumsum([0] + [len(p) for p in polylines])
    _, nearest = cKDTree(vertices).query(points)
    loop = np.searchsorted(offsets, nearest, side="right") - 1
    first, size = offsets[loop], offsets[loop + 1] - offsets[loop]
    local = nearest - first
    distance = np.full(len(points), np.inf)
    for neighbour in (first + (local - 1) % size, first + (local + 1) % size):
        a, b = vertices[nearest], vertices[neighbour]
        ab = b - a
        t = np.clip(np.sum((points - a) * ab, axis=1) / np.sum(ab * ab, axis=1), 0.0, 1.0)
        distance = np.minimum(distance, np.linalg.norm(points - (a + t[:, None] * ab), axis=1))
    return distance


# --------------------------------------------------------------------------- argument checks


def _require_positive(value: float, name: str) -> None:
    if not (np.isfinite(value) and value > 0):
        raise ConfigError(f"{name} must be a positive number, got {value}")


def _as_pair(value: Sequence[float], name: str) -> tuple[float, float]:
    pair = np.asarray(value, dtype=np.float64)
    if pair.shape != (2,) or not np.isfinite(pair).all():
        raise ConfigError(f"{name} must be two finite numbers (x, y), got {value}")
    return float(pair[0]), float(pair[1])


def _control_points(value: Sequence[Sequence[float]], name: str) -> np.ndarray:
    points = np.asarray(value, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < 3:
        raise ConfigError(
            f"{name}: need at least 3 control points (x, y), got shape {points.shape}"
        )
    if not np.isfinite(points).all():
        raise ConfigError(f"{name}: control points must be finite")
    if (np.linalg.norm(np.diff(np.vstack([points, points[:1]]), axis=0), axis=1) == 0).any():
        raise ConfigError(f"{name}: consecutive control points must differ")
    return points


def _as_points(points: np.ndarray, dim: int) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64)
    if dim == 1 and points.ndim == 1:
        points = points[:, None]
    if points.ndim != 2 or points.shape[1] != dim:
        raise ValueError(f"points must be an (n, {dim}) array, got shape {points.shape}")
    return points
