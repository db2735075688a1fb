"""Closed boundary curves: polygon, circle and spline loops sampled finely, and the polyline
geometry every domain check uses (areas, crossings, membership, distances).

Splines are periodic cubic interpolants through the control points (chord-length
parameter); gmsh receives each span as its exact cubic Bezier curve
(:func:`bezier_spans`), so the meshed curve, the fine polyline and the membership test
describe the same curve.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial import Delaunay, cKDTree

from sphpf import ConfigError

# Fine sampling of the exact curves: chords of a circle sampled this finely deviate from it
# by r (1 - cos(pi / n)) ~ 4e-6 r; a spline span of length ~2 deviates by ~1e-5.
SAMPLES_PER_CIRCLE = 2048
SAMPLES_PER_EDGE = 256
SAMPLES_PER_SPLINE_SPAN = 128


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
        return signed_area(self.polyline)

    @property
    def perimeter(self) -> float:
        """Length of the closed polyline."""
        return float(
            np.linalg.norm(np.roll(self.polyline, -1, axis=0) - self.polyline, axis=1).sum()
        )


def polygon_loop(corners: np.ndarray) -> Loop:
    """A counter-clockwise polygon; each edge sampled at SAMPLES_PER_EDGE points."""
    if signed_area(corners) < 0:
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


def circle_loop(centre: np.ndarray, radius: float, clockwise: bool) -> Loop:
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


def bezier_spans(control_points: np.ndarray) -> np.ndarray:
    """Each span of the spline as its exact cubic Bezier control polygon, ``(spans, 4, 2)``."""
    spline, knots = _periodic_spline(control_points)
    h = np.diff(knots)[:, None]
    start, end = spline(knots[:-1]), spline(knots[1:])
    slope = spline.derivative()
    return np.stack(
        [start, start + h / 3 * slope(knots[:-1]), end - h / 3 * slope(knots[1:]), end], axis=1
    )


def spline_loop(control_points: np.ndarray, clockwise: bool, name: str) -> Loop:
    polyline = _spline_polyline(control_points)
    area = signed_area(polyline)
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


def resample(piece: np.ndarray, spacing: float) -> np.ndarray:
    """Equally spaced points in arc length along an open polyline, its last point left out."""
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(piece, axis=0), axis=1))])
    count = max(1, int(round(arc[-1] / spacing)))
    s = arc[-1] * np.arange(count) / count
    return np.column_stack([np.interp(s, arc, piece[:, k]) for k in range(piece.shape[1])])


def signed_area(polyline: np.ndarray) -> float:
    x, y = polyline[:, 0], polyline[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _segments(polyline: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return polyline, np.roll(polyline, -1, axis=0)


def cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _proper_crossings(a0, a1, b0, b1) -> np.ndarray:
    """Pairwise: does segment ``a0[i]a1[i]`` cross segment ``b0[j]b1[j]`` (strictly)?"""
    da, db = (a1 - a0)[:, None, :], (b1 - b0)[None, :, :]
    side_b0 = cross2(da, b0[None, :, :] - a0[:, None, :])
    side_b1 = cross2(da, b1[None, :, :] - a0[:, None, :])
    side_a0 = cross2(db, a0[:, None, :] - b0[None, :, :])
    side_a1 = cross2(db, a1[:, None, :] - b0[None, :, :])
    return (side_b0 * side_b1 < 0) & (side_a0 * side_a1 < 0)


def polylines_cross(first: np.ndarray, second: np.ndarray) -> bool:
    return bool(_proper_crossings(*_segments(first), *_segments(second)).any())


def _polyline_self_intersects(polyline: np.ndarray) -> bool:
    crossings = _proper_crossings(*_segments(polyline), *_segments(polyline))
    n = len(polyline)
    i, j = np.nonzero(crossings)
    # Neighbouring segments share an end point; only non-neighbours count.
    apart = (np.abs(i - j) > 1) & (np.abs(i - j) < n - 1)
    return bool(apart.any())


def points_in_polylines(points: np.ndarray, polylines: Sequence[np.ndarray]) -> np.ndarray:
    """Even-odd rule over all closed polylines (crossing number of a ray towards +x)."""
    starts = np.vstack([p for p in polylines])
    ends = np.vstack([np.roll(p, -1, axis=0) for p in polylines])
    return _crossing_parity(np.ascontiguousarray(points, dtype=np.float64), starts, ends)


def triangles_inside(points: np.ndarray, polylines: Sequence[np.ndarray]) -> np.ndarray:
    """The Delaunay triangles of ``points`` (n, 2) whose centroid lies inside the closed
    ``polylines`` (even-odd rule): a triangulation of the nodes of a domain that does not
    bridge its holes and cavities. Returns (m, 3) int64 vertex indices, counter-clockwise."""
    triangles = Delaunay(points).simplices.astype(np.int64)
    if len(polylines):
        triangles = triangles[points_in_polylines(points[triangles].mean(axis=1), polylines)]
    a, b, c = (points[triangles[:, k]] for k in range(3))
    clockwise = cross2(b - a, c - a) < 0
    triangles[clockwise] = triangles[clockwise][:, [0, 2, 1]]
    return triangles


@numba.njit(cache=True, parallel=True)
def _crossing_parity(points, starts, ends):
    # A hot loop: every point against every fine boundary segment (points independent).
    inside = np.zeros(points.shape[0], dtype=np.bool_)
    for i in numba.prange(points.shape[0]):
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


def closest_on_polylines(points: np.ndarray, polylines: Sequence[np.ndarray]) -> np.ndarray:
    """The nearest point of the closed polylines to each point (on the nearest vertex's two
    segments, as :func:`distance_to_polylines`): a wall's foot point, whose reflection
    ``2 p - x`` mirrors ``x`` across the wall's tangent (a corner's: the point reflection)."""
    vertices = np.vstack(polylines)
    offsets = np.cumsum([0] + [len(p) for p in polylines])
    _, nearest = cKDTree(vertices).query(points)
    loop = np.searchsorted(offsets, nearest, side="right") - 1
    first, size = offsets[loop], offsets[loop + 1] - offsets[loop]
    local = nearest - first
    best = vertices[nearest].copy()
    distance = np.linalg.norm(points - best, axis=1)
    for neighbour in (first + (local - 1) % size, first + (local + 1) % size):
        a, b = vertices[nearest], vertices[neighbour]
        ab = b - a
        t = np.clip(np.sum((points - a) * ab, axis=1) / np.sum(ab * ab, axis=1), 0.0, 1.0)
        foot = a + t[:, None] * ab
        d = np.linalg.norm(points - foot, axis=1)
        closer = d < distance
        best[closer], distance[closer] = foot[closer], d[closer]
    return best


def distance_to_polylines(points: np.ndarray, polylines: Sequence[np.ndarray]) -> np.ndarray:
    """Distance to the nearest of the closed polylines: the nearest vertex's two segments."""
    return np.linalg.norm(points - closest_on_polylines(points, polylines), axis=1)
