"""Domain builders, registered by name in :data:`sphpf.geometry.GEOMETRIES`:

- ``square``: ``[x0, x0 + length]^2``, default ``[0, 6]^2`` (the paper's dendrite box).
- ``disk``: a disk of radius 3 centred in the same box.
- ``square_with_hole``: the 6 x 6 square with a central circular obstacle of radius 0.5
  (paper Fig. 26).
- ``spline_with_cavity``: a closed spline outline with an irregular spline cavity inside
  (paper Figs. 30-31).
- ``bar``: the 1D interval ``[0, length]`` of the paper's Eqs. (96)-(98), default ``L = 50``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from sphpf import ConfigError
from sphpf.geometry.curves import (
    circle_loop,
    distance_to_polylines,
    points_in_polylines,
    polygon_loop,
    polylines_cross,
    spline_loop,
)
from sphpf.geometry.domain import Domain, require_positive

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


def square(length: float = 6.0, origin: Sequence[float] = (0.0, 0.0)) -> Domain:
    """The square ``[x0, x0 + length] x [y0, y0 + length]``.

    Parameters
    ----------
    length : float
        Side length (> 0).
    origin : (2,) sequence
        Lower-left corner ``(x0, y0)``.
    """
    require_positive(length, "length")
    x0, y0 = _as_pair(origin, "origin")
    corners = np.array([[x0, y0], [x0 + length, y0], [x0 + length, y0 + length], [x0, y0 + length]])
    outer = polygon_loop(corners)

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


def disk(radius: float = 3.0, centre: Sequence[float] = (3.0, 3.0)) -> Domain:
    """The closed disk ``|x - centre| <= radius``.

    Parameters
    ----------
    radius : float
        Radius (> 0).
    centre : (2,) sequence
        Centre.
    """
    require_positive(radius, "radius")
    c = np.array(_as_pair(centre, "centre"))
    outer = circle_loop(c, radius, clockwise=False)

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
    require_positive(length, "length")
    require_positive(hole_radius, "hole_radius")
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
    outer = polygon_loop(corners)
    hole = circle_loop(c, hole_radius, clockwise=True)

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
    outer = spline_loop(_control_points(outline, "outline"), clockwise=False, name="outline")
    loops = [outer]
    if cavity is not None:
        hole = spline_loop(_control_points(cavity, "cavity"), clockwise=True, name="cavity")
        inside_outer = points_in_polylines(hole.polyline, (outer.polyline,))
        if not inside_outer.all() or polylines_cross(hole.polyline, outer.polyline):
            raise ConfigError("cavity: the cavity curve must lie strictly inside the outline curve")
        loops.append(hole)
    polylines = tuple(loop.polyline for loop in loops)

    def inside(p: np.ndarray) -> np.ndarray:
        # Even-odd rule over all loops: inside the outline and outside the cavity.
        return points_in_polylines(p, polylines)

    widths = [4 * abs(loop.signed_area) / loop.perimeter for loop in loops]
    if len(loops) == 2:
        widths.append(float(distance_to_polylines(loops[1].polyline, (loops[0].polyline,)).min()))
    return Domain(
        name="spline_with_cavity",
        dim=2,
        bbox=np.array([outer.polyline.min(axis=0), outer.polyline.max(axis=0)]),
        loops=tuple(loops),
        area=float(sum(loop.signed_area for loop in loops)),  # holes are clockwise: negative
        feature_size=float(min(widths)),
        inside=inside,
    )


def bar(length: float = 50.0) -> Domain:
    """The 1D bar ``[0, length]`` (paper Eqs. 96-98 use ``L = 50``).

    Parameters
    ----------
    length : float
        Length (> 0).
    """
    require_positive(length, "length")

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
