"""Diagnostics of a phase field: solid fraction, tip distance, 0.5-isocontour, arm count.

Inputs are generic so that the grid solver and the particle solver share them:

- a field is sampled through a *sampler*, a callable ``sampler(points (n, 2)) -> values (n,)``:
  :func:`grid_sampler` (bilinear on a rectilinear grid), :func:`scattered_sampler`
  (piecewise-linear on the Delaunay triangulation of particles), or any callable such as a
  ``scipy.interpolate.LinearNDInterpolator``;
- shapes are described by points, e.g. the vertices of the psi = 0.5 isocontour.

The preferred growth directions of Kobayashi's anisotropy (Eq. 26) are
``theta0 + 2 pi k / mode``, k = 0 .. mode - 1.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numba
import numpy as np
from scipy.interpolate import RegularGridInterpolator

Sampler = Callable[[np.ndarray], np.ndarray]


def solid_fraction(psi: np.ndarray, volume: float | np.ndarray) -> float:
    """Volume fraction of solid, ``sum(clip(psi, 0, 1) V) / sum(V)``.

    Parameters
    ----------
    psi
        Phase field (1 solid, 0 liquid) at cells or particles, any shape.
    volume
        The cell or particle volumes, a scalar (uniform) or an array shaped like ``psi``.
        psi is clipped to [0, 1] because its small over- and undershoots are not solid.
    """
    psi = np.clip(np.asarray(psi, dtype=float), 0.0, 1.0)
    volume = np.broadcast_to(np.asarray(volume, dtype=float), psi.shape)
    return float(np.sum(psi * volume) / np.sum(volume))


# --- samplers -------------------------------------------------------------------------------


def grid_sampler(values: np.ndarray, x: np.ndarray, y: np.ndarray) -> Sampler:
    """Bilinear sampler of ``values[j, i]`` at ``(x[i], y[j])`` (a rectilinear grid).

    Points beyond the outermost cell centres are clamped onto them: with mirrored (zero-flux)
    ghost cells the field is constant over that last half cell.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    interpolator = RegularGridInterpolator((y, x), np.asarray(values, dtype=float))

    def sample(points: np.ndarray) -> np.ndarray:
        points = np.atleast_2d(points)
        px = np.clip(points[:, 0], x[0], x[-1])
        py = np.clip(points[:, 1], y[0], y[-1])
        return interpolator(np.column_stack([py, px]))

    return sample


def scattered_sampler(points: np.ndarray, values: np.ndarray) -> Sampler:
    """Piecewise-linear sampler of particle values on their Delaunay triangulation.

    Values outside the particles' convex hull are nan. This is scipy's
    ``LinearNDInterpolator(points, values)`` (which any function here also accepts as a
    sampler), computed with matplotlib's triangulation: scipy's barycentric transforms make one
    small LAPACK call per triangle, which a multi-threaded OpenBLAS on a loaded machine slowed
    500-fold in our trial (6000 particles: 14 s instead of 0.03 s); matplotlib's needs none.
    """
    import matplotlib.tri as mtri

    points = np.asarray(points, dtype=float)
    triangulation = mtri.Triangulation(points[:, 0], points[:, 1])
    interpolator = mtri.LinearTriInterpolator(triangulation, np.asarray(values, dtype=float))

    def sample(query: np.ndarray) -> np.ndarray:
        query = np.atleast_2d(query)
        return np.ma.filled(interpolator(query[:, 0], query[:, 1]).astype(float), np.nan)

    return sample


GRID_BLOCK = 1 << 15  # grid points per sampler call: its temporaries scale with the call


def sample_on_grid(sampler: Sampler, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Values (len(y), len(x)) of a sampler on a grid, e.g. to contour a particle field.

    Sampled a block of grid rows at a time: a triangulation sampler's temporaries are a few
    hundred bytes a query point, the final contour's peak at half the particle spacing
    (issue 10). Each point's value does not depend on the others sampled with it."""
    out = np.empty((len(y), len(x)))
    rows = max(1, GRID_BLOCK // max(1, len(x)))
    for start in range(0, len(y), rows):
        X, Y = np.meshgrid(x, y[start:start + rows])
        out[start:start + rows] = sampler(np.column_stack([X.ravel(), Y.ravel()])).reshape(
            X.shape)
    return out


def scattered_on_grid(points: np.ndarray, values: np.ndarray, x: np.ndarray,
                      y: np.ndarray) -> np.ndarray:
    """``sample_on_grid(scattered_sampler(points, values), x, y)``, to round-off, without
    locating each grid point: every Delaunay triangle writes the grid points it covers
    (piecewise-linear, barycentric), the others stay nan (outside the convex hull). The
    final contour of the default job samples 361,201 grid points: 0.86 s here against 2.64 s
    through matplotlib's point locator, the triangulation included in both (issue 10).
    ``x``, ``y``: increasing."""
    import matplotlib.tri as mtri

    points = np.ascontiguousarray(points, dtype=float)
    triangles = mtri.Triangulation(points[:, 0], points[:, 1]).triangles.astype(np.int64)
    corners = points[triangles]  # (m, 3, 2)
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    # the grid columns and rows each triangle's bounding box spans
    columns = np.column_stack([np.searchsorted(x, corners[:, :, 0].min(axis=1), "left"),
                               np.searchsorted(x, corners[:, :, 0].max(axis=1), "right")])
    rows = np.column_stack([np.searchsorted(y, corners[:, :, 1].min(axis=1), "left"),
                            np.searchsorted(y, corners[:, :, 1].max(axis=1), "right")])
    out = np.full((len(y), len(x)), np.nan)
    _rasterize(corners, np.asarray(values, dtype=float)[triangles], columns, rows, x, y, out)
    return out


@numba.njit(cache=True)
def _rasterize(corners, corner_values, columns, rows, x, y, out):
    for t in range(corners.shape[0]):
        ax, ay = corners[t, 0, 0], corners[t, 0, 1]
        bx, by = corners[t, 1, 0] - ax, corners[t, 1, 1] - ay
        cx, cy = corners[t, 2, 0] - ax, corners[t, 2, 1] - ay
        area = bx * cy - by * cx
        if area == 0.0:
            continue
        for j in range(rows[t, 0], rows[t, 1]):
            py = y[j] - ay
            for i in range(columns[t, 0], columns[t, 1]):
                px = x[i] - ax
                weight_b = (px * cy - py * cx) / area
                weight_c = (bx * py - by * px) / area
                weight_a = 1.0 - weight_b - weight_c
                # a point on an edge (to round-off) belongs to either neighbour
                if min(weight_a, weight_b, weight_c) >= -1e-12:
                    out[j, i] = (weight_a * corner_values[t, 0] + weight_b * corner_values[t, 1]
                                 + weight_c * corner_values[t, 2])


# --- tip distance ---------------------------------------------------------------------------


def growth_directions(theta0: float, mode: int) -> np.ndarray:
    """Preferred growth angles ``theta0 + 2 pi k / mode`` [rad] of Eq. 26."""
    return theta0 + 2.0 * np.pi * np.arange(mode) / mode


def last_crossing(r: np.ndarray, values: np.ndarray, level: float = 0.5) -> float:
    """Largest ``r`` where ``values`` falls through ``level``, linearly interpolated.

    The ray is cut at its first nan (outside a particle cloud). Returns the ray's end when it
    is solid (``>= level``) to the end, and nan when it never reaches ``level``.
    """
    values = np.asarray(values, dtype=float)
    finite = np.isfinite(values)
    if not finite.all():
        n = int(np.argmin(finite))
        r, values = r[:n], values[:n]
    if len(values) == 0:
        return math.nan
    above = values >= level
    falls = np.flatnonzero(above[:-1] & ~above[1:])
    if len(falls) == 0:
        return float(r[-1]) if above[-1] else math.nan
    k = falls[-1]
    s0 = values[k] - level
    s1 = values[k + 1] - level
    return float(r[k] + (r[k + 1] - r[k]) * s0 / (s0 - s1))


def tip_distance(
    sampler: Sampler,
    centre: tuple[float, float],
    theta0: float,
    mode: int,
    r_max: float | np.ndarray,
    dr: float,
    level: float = 0.5,
) -> tuple[float, np.ndarray]:
    """Tip distance along each preferred growth direction from ``centre``.

    On each ray ``centre + r (cos phi, sin phi)``, ``phi = theta0 + 2 pi k / mode``, the field
    is sampled every ``dr`` up to ``r_max`` and the tip is the largest r where it falls through
    ``level`` (:func:`last_crossing`).

    Parameters
    ----------
    sampler
        Field sampler (:func:`grid_sampler`, :func:`scattered_sampler` or any callable).
    centre
        Seed centre.
    theta0, mode
        Orientation [rad] and mode of the anisotropy (Eq. 26).
    r_max
        Ray length, one for all rays or one per ray.
    dr
        Sampling step along the rays (a fraction of the grid or particle spacing).

    Returns
    -------
    (float, ndarray)
        The largest tip distance over the arms and every arm's distance (shape (mode,)).
    """
    angles = growth_directions(theta0, mode)
    r_max = np.broadcast_to(np.asarray(r_max, dtype=float), angles.shape)
    arms = np.empty(mode)
    for k, (phi, length) in enumerate(zip(angles, r_max, strict=True)):
        n = max(int(np.ceil(length / dr)), 1)
        r = np.linspace(0.0, length, n + 1)
        points = np.column_stack([centre[0] + r * np.cos(phi), centre[1] + r * np.sin(phi)])
        arms[k] = last_crossing(r, sampler(points), level)
    tip = float(np.nanmax(arms)) if np.any(np.isfinite(arms)) else math.nan
    return tip, arms


def ray_length_in_box(
    centre: tuple[float, float], angles: np.ndarray, bounds: tuple[float, float, float, float]
) -> np.ndarray:
    """Distance from ``centre`` to the edge of the box ``(x_min, x_max, y_min, y_max)``."""
    x_min, x_max, y_min, y_max = bounds
    c = np.cos(angles)
    s = np.sin(angles)
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(c > 0, (x_max - centre[0]) / c, (x_min - centre[0]) / c)
        ty = np.where(s > 0, (y_max - centre[1]) / s, (y_min - centre[1]) / s)
    # a ray parallel to an axis never meets that axis's walls
    tx = np.where(np.abs(c) < 1e-15, np.inf, tx)
    ty = np.where(np.abs(s) < 1e-15, np.inf, ty)
    return np.maximum(np.minimum(tx, ty), 0.0)


def tip_distance_grid(
    psi: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    centre: tuple[float, float],
    theta0: float,
    mode: int,
    dr: float | None = None,
    level: float = 0.5,
) -> tuple[float, np.ndarray]:
    """:func:`tip_distance` of a grid field, rays to the cell-centre hull, ``dr = dx / 4``."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if dr is None:
        dr = 0.25 * min(np.min(np.diff(x)), np.min(np.diff(y)))
    r_max = ray_length_in_box(centre, growth_directions(theta0, mode), (x[0], x[-1], y[0], y[-1]))
    return tip_distance(grid_sampler(psi, x, y), centre, theta0, mode, r_max, dr, level)


def tip_velocity(time: np.ndarray, tip: np.ndarray) -> np.ndarray:
    """Tip speed ``d tip / dt`` by second-order differences of recorded tip distances."""
    return np.gradient(np.asarray(tip, dtype=float), np.asarray(time, dtype=float))


# --- isocontour and arms --------------------------------------------------------------------


def isocontour(
    values: np.ndarray, x: np.ndarray, y: np.ndarray, level: float = 0.5
) -> list[np.ndarray]:
    """Lines of ``values = level`` on a grid (marching squares, contourpy).

    Parameters
    ----------
    values
        Field ``values[j, i]`` at ``(x[i], y[j])``; a particle field goes through
        :func:`sample_on_grid` first.

    Returns
    -------
    list of ndarray
        One (n, 2) array of (x, y) vertices per line; closed lines repeat their first vertex.
    """
    import contourpy  # matplotlib's contouring engine

    generator = contourpy.contour_generator(
        np.asarray(x, dtype=float),
        np.asarray(y, dtype=float),
        np.asarray(values, dtype=float),
        line_type=contourpy.LineType.Separate,
    )
    return [np.asarray(line) for line in generator.lines(level)]


def radius_profile(
    points: np.ndarray, centre: tuple[float, float], bins: int = 180
) -> tuple[np.ndarray, np.ndarray]:
    """Outer envelope ``r(angle)`` of shape points about ``centre``.

    The angle ``[-pi, pi)`` is cut into ``bins`` equal bins; each bin holds the largest radius
    of its points (the envelope, so side branches folding back do not count twice); empty bins
    are filled by periodic linear interpolation.
    """
    points = np.atleast_2d(np.asarray(points, dtype=float))
    dx = points[:, 0] - centre[0]
    dy = points[:, 1] - centre[1]
    angle = np.arctan2(dy, dx)
    radius = np.hypot(dx, dy)
    index = np.minimum(((angle + np.pi) / (2 * np.pi) * bins).astype(int), bins - 1)
    envelope = np.full(bins, -np.inf)
    np.maximum.at(envelope, index, radius)
    centres = -np.pi + (np.arange(bins) + 0.5) * 2 * np.pi / bins
    filled = np.isfinite(envelope)
    if not filled.all():
        envelope = np.interp(centres, centres[filled], envelope[filled], period=2 * np.pi)
    return centres, envelope


def arm_count(
    points: np.ndarray, centre: tuple[float, float], prominence: float = 0.3, bins: int = 180
) -> int:
    """Number of arms: peaks of the contour's radius against angle.

    Parameters
    ----------
    points
        Shape points, e.g. the vertices of the psi = 0.5 isocontour (:func:`isocontour`).
    centre
        Seed centre.
    prominence
        A peak counts when its prominence exceeds this fraction of the largest radius: a
        4-armed dendrite gives ~0.5 or more, a square 0.29, a disc 0.
    bins
        Angular resolution of :func:`radius_profile`.
    """
    _, r = radius_profile(points, centre, bins)
    # Rotate the periodic profile to start at its minimum and close it there, so that every
    # peak is interior and its prominence is the periodic one.
    start = int(np.argmin(r))
    r = np.concatenate([np.roll(r, -start), r[start : start + 1]])
    return len(prominent_peaks(r, prominence * float(r.max())))


def prominent_peaks(values: np.ndarray, minimum: float) -> np.ndarray:
    """Indices of the local maxima of ``values`` (a plateau: its middle, the ends never)
    whose prominence is at least ``minimum``: the peaks ``scipy.signal.find_peaks(values,
    prominence=minimum)`` returns, without importing scipy.signal (0.5-0.8 s a run).

    A peak's prominence is its height above the higher of the two lowest points between it
    and the nearest higher sample (or the end) on either side."""
    values = np.asarray(values, dtype=float)
    n, peaks, i = len(values), [], 1
    while i < n - 1:
        if values[i - 1] < values[i]:
            ahead = i + 1
            while ahead < n - 1 and values[ahead] == values[i]:
                ahead += 1
            if values[ahead] < values[i]:
                peaks.append((i + ahead - 1) // 2)
                i = ahead
        i += 1
    kept = []
    for peak in peaks:
        height, bases = values[peak], []
        for step in (-1, 1):
            lowest, j = height, peak
            while 0 <= j < n and values[j] <= height:
                lowest = min(lowest, values[j])
                j += step
            bases.append(lowest)
        if height - max(bases) >= minimum:
            kept.append(peak)
    return np.asarray(kept, dtype=np.int64)


# --- tip shape ------------------------------------------------------------------------------


def tip_parabola(
    lines: list[np.ndarray], angle: float, tip: float, depth: float
) -> tuple[float, float, int]:
    """Tip radius ``R`` of the parabola ``s = s0 - n^2 / (2 R)`` fitted to a contour's tip.

    The frame: ``s`` along the unit vector at ``angle`` from the origin (the growth
    direction), ``n`` across it. Of the contour ``lines`` (each an (m, 2) array of
    vertices), the one passing nearest the point ``tip`` on the axis is the tip's; its
    vertices with ``s >= tip - depth`` are fitted by least squares in ``(1, n^2)``. Returns
    ``(R, s0, vertices fitted)``; R is nan when fewer than 3 vertices are in reach or the fit
    does not open backwards.
    """
    direction = np.array([math.cos(angle), math.sin(angle)])
    normal = np.array([-direction[1], direction[0]])
    apex = tip * direction
    best, nearest = None, math.inf
    for line in lines:
        if len(line):
            distance = float(np.min(np.hypot(*(line - apex).T)))
            if distance < nearest:
                best, nearest = line, distance
    if best is None:
        return math.nan, math.nan, 0
    s, n = best @ direction, best @ normal
    near = s >= tip - depth
    if near.sum() < 3:
        return math.nan, math.nan, int(near.sum())
    basis = np.column_stack([np.ones(near.sum()), n[near] ** 2])
    (s0, slope), *_ = np.linalg.lstsq(basis, s[near], rcond=None)
    radius = -0.5 / slope if slope < 0 else math.nan
    return float(radius), float(s0), int(near.sum())



def _cubic_crossing(x: np.ndarray, values: np.ndarray, level: float) -> float:
    """The last ``level`` crossing of ``values`` along ``x`` on the cubic through the four
    nodes around it (nan when it lies within a node of the ends)."""
    linear = last_crossing(x, values, level)
    k = int(np.searchsorted(x, linear)) - 1
    if not math.isfinite(linear) or k < 1 or k + 2 >= len(x):
        return math.nan
    nodes = slice(k - 1, k + 3)
    shift = x[k]  # the cubic in x - x_k keeps its coefficients well scaled
    roots = np.roots(np.polyfit(x[nodes] - shift, values[nodes] - level, 3))
    inside = [r.real + shift for r in roots if abs(r.imag) < 1e-12
              and -1e-9 <= r.real <= x[k + 1] - shift + 1e-9]
    return min(inside, key=lambda r: abs(r - linear)) if inside else linear


def axis_tip_curvature_radius(rows: list[np.ndarray], x: np.ndarray,
                              offsets: tuple[float, float, float],
                              level: float = 0.0) -> float:
    """Radius of curvature at the tip of the ``level`` set of a field symmetric about the x
    axis, from three rows of it along ``x`` at the distances ``offsets`` from the axis in a
    plane through it: each row's last crossing ``s_j`` (on the cubic through the four nodes
    around it) samples the contour ``s(y) = s_0 - y^2 / (2 rho) + c y^4`` at ``y_j``, and
    the three are solved for ``1 / rho``. Rows at 0, h, 2h read a depth of ``2 h^2 / rho``
    only (0.09 W0 for rho = 14 W0 at h = 0.8 W0): the tip's own curvature, where a parabola
    fitted over a depth reads the shape behind the tip too (a 3D dendrite's tip is no
    paraboloid). nan when a crossing is missing or the contour does not bend back."""
    # phi = tanh(d / sqrt 2) across an interface: the crossings are read on artanh(phi), about
    # linear through the interface where phi itself bends over a node or two
    s = [_cubic_crossing(x, np.arctanh(np.clip(np.asarray(row, dtype=float), -1.0 + 1e-15,
                                                1.0 - 1e-15)), math.atanh(level))
         for row in rows]
    if not all(math.isfinite(v) for v in s):
        return math.nan
    y = np.asarray(offsets, dtype=float)
    _, curvature, _ = np.linalg.solve(np.column_stack([np.ones(3), -0.5 * y**2, y**4]), s)
    return float(1.0 / curvature) if curvature > 0 else math.nan
