"""The Gauss band's index sets kept by updates (issue 28: a rebuild's work follows what
changed, not the band's size): :class:`BandMarks` counts, per cloud point, the interface
points, active points and stencil rows that reach it, and a rebuild adds and removes only
the balls of the points that changed. :func:`sphpf.discretization.gauss_band.band_sets` is
the sets' definition from scratch; the two give the same sets (tested)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numba import njit

from sphpf import NumericalError
from sphpf.discretization.gauss_band import (
    GaussSets,
    StencilRows,
    interface_points,
    set_grid,
)
from sphpf.discretization.gauss_cloud import GaussCloud


class BandMarks:
    """The sets of :func:`band_sets` kept by updates (issue 28: a rebuild's work follows
    what changed, not the band's size). Per cloud point: ``cover``, the interface points
    within half_width (active: cover > 0); ``near``, the active points within the rebuild
    margin, and ``near_all``, all points within it (counted when the point first becomes
    active; watch: an active point with ``near < near_all``, an inactive point that close);
    ``reads``, the active stencil rows that read it, ghosts as their parents (the
    coefficient set: active or read). A rebuild adds and removes the balls of the interface
    points that changed, then of the points that entered or left the band, then the rows of
    those that did: the same comparisons of the same squared distances as the search from
    scratch, in any order (integer counts), so the same sets. Its cost: the balls of the
    points that changed (cell-list loops, :func:`_ball_count`) and, per point of the cloud,
    a few vectorized passes over boolean marks (~1 ns a point)."""

    def __init__(self, cloud: GaussCloud, half_width: float, margin: float, tol: float,
                 pairs: np.ndarray):
        self.cloud, self.tol, self.pairs = cloud, float(tol), pairs
        self.reach = half_width * (1.0 + 1e-10)  # as band_sets
        self.margin, self.far = float(margin), half_width + margin
        self.grid = set_grid(cloud, half_width)
        n = cloud.n
        self.interface = np.zeros(n, bool)
        self.active = np.zeros(n, bool)
        self.cover = np.zeros(n, np.int32)
        self.near = np.zeros(n, np.int32)
        self.near_all = np.full(n, -1, np.int32)
        self.reads = np.zeros(n, np.int32)
        self.rows_counted = np.zeros(n, bool)  # active points whose row is in ``reads``

    def _balls(self, centres: np.ndarray, radius: float, sign: int, counts: np.ndarray,
               root: bool) -> None:
        g = self.grid
        _ball_count(self.cloud.x, g.order, g.start, g.origin, g.size, g.shape[0], g.shape[1],
                    np.ascontiguousarray(centres, dtype=np.int64), radius, sign, counts, root)

    def update(self, psi: np.ndarray) -> tuple[GaussSets, np.ndarray]:
        """The band around psi's interface (the coefficient set left to :meth:`coefficient`)
        and the points that left it."""
        interface = np.zeros(self.cloud.n, bool)
        found = interface_points(self.cloud, psi, self.tol, self.pairs)
        if not len(found):
            tol = self.tol
            raise NumericalError("the narrow band found no interface: psi has no value in "
                                 f"(narrow_band.tol, 1 - narrow_band.tol) = ({tol:g}, "
                                 f"{1 - tol:g})")
        interface[found] = True
        self._balls(np.flatnonzero(interface & ~self.interface), self.reach, 1, self.cover,
                    False)
        self._balls(np.flatnonzero(self.interface & ~interface), self.reach, -1, self.cover,
                    False)
        self.interface = interface
        active = self.cover > 0
        entered = np.flatnonzero(active & ~self.active)
        left = np.flatnonzero(self.active & ~active)
        # the edge as band_sets measures it: sqrt of the squared distance against margin
        self._balls(entered, self.margin, 1, self.near, True)
        self._balls(left, self.margin, -1, self.near, True)
        fresh = entered[self.near_all[entered] < 0]
        if len(fresh):
            self.near_all[fresh] = 0
            _ball_sizes(self.cloud.x, self.grid.order, self.grid.start, self.grid.origin,
                        self.grid.size, self.grid.shape[0], self.grid.shape[1], fresh,
                        self.margin, self.near_all)
        self.active = active
        ids = np.flatnonzero(active)
        watch = ids[self.near[ids] < self.near_all[ids]]
        return GaussSets(ids, np.zeros(0, np.int64), watch, entered, found), left

    def coefficient(self, rows: StencilRows, sets: GaussSets, left: np.ndarray) -> np.ndarray:
        """:func:`coefficient_set` of ``sets.active`` from the rows of the points that
        entered (their rows built) and left since the last band."""
        cloud = self.cloud
        entered = sets.new
        if (rows.row_of[entered] < 0).any():
            raise ValueError("an active band point has no stencil row (build its rows first)")
        for ids, sign in ((left[self.rows_counted[left]], -1), (entered, 1)):
            _row_reads(rows.row_of, rows.index, rows.length, cloud.ghost_parent, cloud.n,
                       np.ascontiguousarray(ids, dtype=np.int64), sign, self.reads)
        self.rows_counted[left] = False
        self.rows_counted[entered] = True
        return np.flatnonzero(self.active | (self.reads > 0))

    def restore(self, sets: GaussSets, rows: StencilRows) -> None:
        """The marks of a checkpoint's band (its interface and active points): counted
        from nothing, as the first band is."""
        interface = np.zeros(self.cloud.n, bool)
        interface[sets.interface] = True
        self._balls(sets.interface, self.reach, 1, self.cover, False)
        self.interface = interface
        active = np.zeros(self.cloud.n, bool)
        active[sets.active] = True
        if not np.array_equal(active, self.cover > 0):
            raise ValueError("the checkpoint's active points are not its interface's band")
        self._balls(sets.active, self.margin, 1, self.near, True)
        self.near_all[sets.active] = 0
        _ball_sizes(self.cloud.x, self.grid.order, self.grid.start, self.grid.origin,
                    self.grid.size, self.grid.shape[0], self.grid.shape[1],
                    np.ascontiguousarray(sets.active, dtype=np.int64), self.margin,
                    self.near_all)
        self.active = active
        self.coefficient(rows, dataclasses.replace(sets, new=sets.active),
                         np.zeros(0, np.int64))

    def edge_distances(self, ids: np.ndarray) -> np.ndarray:
        """Each point's distance to the nearest inactive point (inf beyond half_width +
        margin), as :func:`band_sets` measured it (the square root of the same squared
        distance, which cKDTree returns)."""
        g = self.grid
        out = np.full(len(ids), np.inf)
        _nearest_inactive(self.cloud.x, g.order, g.start, g.origin, g.size, g.shape[0],
                          g.shape[1], np.ascontiguousarray(ids, dtype=np.int64), self.active,
                          self.far, out)
        return out


@njit(cache=True)
def _cell(x, origin, size):
    """A point's cell on a :class:`sphpf.neighbors.CellGrid` (its own formula)."""
    return int(math.floor((x[0] - origin[0]) / size)), int(math.floor((x[1] - origin[1]) /
                                                                       size))


@njit(cache=True)
def _ball_count(x, order, start, origin, size, nx, ny, centres, radius, sign, counts, root):
    """``counts[p] += sign`` for every cloud point p within ``radius`` of each centre:
    ``d^2 <= radius^2``, or with ``root`` ``sqrt(d^2) <= radius``, d^2 summed as cKDTree
    sums it (x then y)."""
    reach = int(math.floor(radius / size * (1.0 + 1e-9))) + 1
    r2 = radius * radius
    for k in range(centres.shape[0]):
        q = centres[k]
        cx, cy = _cell(x[q], origin, size)
        for i in range(max(cx - reach, 0), min(cx + reach, nx - 1) + 1):
            for j in range(max(cy - reach, 0), min(cy + reach, ny - 1) + 1):
                key = i * ny + j
                for slot in range(start[key], start[key + 1]):
                    p = order[slot]
                    dx = x[q, 0] - x[p, 0]
                    dy = x[q, 1] - x[p, 1]
                    d2 = dx * dx + dy * dy
                    if (math.sqrt(d2) <= radius) if root else (d2 <= r2):
                        counts[p] += sign


@njit(cache=True)
def _ball_sizes(x, order, start, origin, size, nx, ny, centres, radius, counts):
    """``counts[q] +=`` the cloud points within ``radius`` of each centre q (itself
    included; ``sqrt(d^2) <= radius`` as :func:`_ball_count` with ``root``)."""
    reach = int(math.floor(radius / size * (1.0 + 1e-9))) + 1
    for k in range(centres.shape[0]):
        q = centres[k]
        cx, cy = _cell(x[q], origin, size)
        total = 0
        for i in range(max(cx - reach, 0), min(cx + reach, nx - 1) + 1):
            for j in range(max(cy - reach, 0), min(cy + reach, ny - 1) + 1):
                key = i * ny + j
                for slot in range(start[key], start[key + 1]):
                    p = order[slot]
                    dx = x[q, 0] - x[p, 0]
                    dy = x[q, 1] - x[p, 1]
                    if math.sqrt(dx * dx + dy * dy) <= radius:
                        total += 1
        counts[q] += total


@njit(cache=True)
def _nearest_inactive(x, order, start, origin, size, nx, ny, ids, active, far, out):
    """``out[k]``: the distance from ``ids[k]`` to the nearest point not ``active``, where
    it is below ``far`` (else ``out[k]`` is left)."""
    reach = int(math.floor(far / size * (1.0 + 1e-9))) + 1
    for k in range(ids.shape[0]):
        q = ids[k]
        cx, cy = _cell(x[q], origin, size)
        best = np.inf
        for i in range(max(cx - reach, 0), min(cx + reach, nx - 1) + 1):
            for j in range(max(cy - reach, 0), min(cy + reach, ny - 1) + 1):
                key = i * ny + j
                for slot in range(start[key], start[key + 1]):
                    p = order[slot]
                    if active[p]:
                        continue
                    dx = x[q, 0] - x[p, 0]
                    dy = x[q, 1] - x[p, 1]
                    best = min(best, math.sqrt(dx * dx + dy * dy))
        if best < far:
            out[k] = best


@njit(cache=True)
def _row_reads(row_of, index, length, ghost_parent, n, ids, sign, reads):
    """``reads[j] += sign`` for every entry j of the stencil rows of ``ids`` (a ghost as
    its parent; a parent read twice counts twice)."""
    for k in range(ids.shape[0]):
        r = row_of[ids[k]]
        for m in range(length[r]):
            j = index[r, m]
            reads[j if j < n else ghost_parent[j - n]] += sign


def band_margin(cloud: GaussCloud, psi: np.ndarray, marks: BandMarks,
                pairs: np.ndarray) -> float:
    """Smallest distance from the psi = 0.5 crossing to the active set's edge: over the
    points at a 0.5 crossing, the distance to the nearest inactive point at the last
    rebuild (``marks``'; nan: no crossing; 0: the crossing left the band; inf: none within
    half_width + margin)."""
    crossing = interface_points(cloud, psi, 0.0, pairs, level=0.5)
    if not len(crossing):
        return math.nan
    if not marks.active[crossing].all():
        return 0.0
    return float(marks.edge_distances(crossing).min())
