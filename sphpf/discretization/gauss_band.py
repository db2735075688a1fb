"""The Gauss band (paper section 3, Fig. 7 c-d, DESIGN note 10): the refinement particles are
the physical Gauss points of the triangles of the mesh whose vertices are the domain
particles (``particles=mesh``), all inactive at the start; those near the interface are
active. This module holds the band's index sets and its psi stencil rows over the cloud
(:mod:`sphpf.discretization.gauss_cloud`: the Gauss points and their wall ghosts), rows
built for new particles only and cached by particle id.

- the index sets (:func:`band_sets`), the lattice band's rules on scattered points:
  ``active``: within ``half_width`` of an interface point (psi in (tol, 1 - tol), or a 0.5
  crossing to a neighbour); ``watch``: active points within ``rebuild_margin`` of the
  nearest inactive point (the active set's edge; a wall is no edge: ghosts are never
  inactive points); the rebuild predicate is the paper's: some watch point has psi in
  (tol, 1 - tol). The coefficient set (where eps^2 and the anisotropy products are
  evaluated) is the active points and every point their stencils read, a ghost read as its
  parent (:func:`coefficient_set`).
- the stencil rows (:func:`ensure_stencil_rows`): the band kernel family's interpolants
  (Eq. 19's gradient weights, the Laplacian weights of ``kernel.laplacian``) of a point over
  the cloud and its ghosts within ``kernel.h`` mean spacings; a near-flat RBF row whose
  spread exceeds ``kernel.max_spread`` is refitted with gamma moved away from the flat limit,
  as on the domain particles (:mod:`sphpf.discretization.refit`). A row depends on its point
  alone (the neighbour search and the local solve are per point), so a row is the same
  whichever rebuild builds it: a resumed run builds its rows in one batch, bit for bit.
  Each row also stores its Gershgorin measure ``|L_ii| + sum_j |L_ij|`` (the difference
  form's diagonal and off-diagonal weights), which bounds the spectral radius of any active
  operator made of such rows (the step's bound, :mod:`sphpf.steppers.gauss_band`).
- the searches of a rebuild (issue 28) run over the points of the cells near the points
  they are asked about (:class:`sphpf.neighbors.CellGrid`: a row's crop, the balls of the
  points whose marks change), not over the whole cloud or the bounding box of the
  interface: each cell set is a superset of what the search needs, in id order, so rows are
  those of a search over the whole cloud, bit for bit, while a row costs the same whatever
  the band's size. The stepper's sets are the updates of the last band's by
  :class:`sphpf.discretization.band_marks.BandMarks` (the work follows the points that
  changed); :func:`band_sets` is their definition from scratch, and the two give the same
  sets.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from numba import njit
from scipy.spatial import cKDTree

from sphpf import NumericalError
from sphpf.approx import FAMILIES, build_interpolants
from sphpf.discretization.gauss_cloud import GaussCloud
from sphpf.neighbors import CELL_OVER_REACH, CellGrid
from sphpf.operators import laplacian_weights

#: neighbours closer than this many mean spacings share a 0.5 crossing (a sharp seed)
CROSSING_REACH = 1.5


def crossing_pairs(cloud: GaussCloud) -> np.ndarray:
    """Pairs of cloud points closer than :data:`CROSSING_REACH` mean spacings, (p, 2)."""
    tree = cKDTree(cloud.x[:cloud.n])
    return tree.query_pairs(CROSSING_REACH * cloud.spacing, output_type="ndarray")


# --------------------------------------------------------------------------- index sets


@dataclass(frozen=True)
class GaussSets:
    """One band's index sets (cloud ids, ascending); ``interface``: the interface points
    the band was built around (the marks' start on resume,
    :class:`~sphpf.discretization.band_marks.BandMarks`)."""

    active: np.ndarray
    coefficient: np.ndarray
    watch: np.ndarray
    new: np.ndarray
    interface: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))


def interface_points(cloud: GaussCloud, psi: np.ndarray, tol: float, pairs: np.ndarray,
                     level: float | None = None) -> np.ndarray:
    """Cloud points with psi in (tol, 1 - tol) (none with ``level``), or at a ``level``
    (default 0.5) crossing to a pair neighbour."""
    values = psi[:cloud.n]
    mask = (values > tol) & (values < 1.0 - tol) if level is None else \
        np.zeros(cloud.n, bool)
    solid = values >= (0.5 if level is None else level)
    cross = pairs[solid[pairs[:, 0]] != solid[pairs[:, 1]]]
    mask[cross.ravel()] = True
    return np.flatnonzero(mask)


def set_grid(cloud: GaussCloud, half_width: float) -> CellGrid:
    """The cells :func:`band_sets` searches by: a third of ``half_width`` a side, so that
    the points within half_width of the interface lie within three cells of it."""
    return CellGrid(cloud.x[:cloud.n], CELL_OVER_REACH * half_width / 3.0)


def band_sets(cloud: GaussCloud, psi: np.ndarray, tol: float, pairs: np.ndarray,
              half_width: float, margin: float, previous: np.ndarray | None = None,
              grid: CellGrid | None = None) -> GaussSets:
    """The band around psi's interface from scratch (module docstring; widths in
    coordinate units): the definition
    :class:`~sphpf.discretization.band_marks.BandMarks` keeps by updates (the stepper's
    path; tests hold the two equal). The coefficient set is left empty: it follows from the
    active points' stencil rows (:func:`coefficient_set`). ``grid``: the cells of
    ``cloud.x[:cloud.n]`` (built here if None); the searches run over the points of the
    cells near the band only (supersets of the points each needs, so the sets are those of
    a search over the whole cloud)."""
    interface = interface_points(cloud, psi, tol, pairs)
    if not len(interface):
        raise NumericalError("the narrow band found no interface: psi has no value in "
                             f"(narrow_band.tol, 1 - narrow_band.tol) = ({tol:g}, {1 - tol:g})")
    x = cloud.x[:cloud.n]
    grid = set_grid(cloud, half_width) if grid is None else grid
    reach = half_width * (1.0 + 1e-10)
    is_active = np.zeros(cloud.n, bool)
    is_active[interface] = True  # at distance 0 from the interface
    # the other points within half_width of the interface: among the cells near it, the
    # distances to the interface points near them (each point's nearest is among those)
    near = grid.near(x[interface], reach)
    near = near[~is_active[near]]
    if len(near):
        around = grid.near(x[near], reach)
        centres = around[is_active[around]]
        distance, _ = cKDTree(x[centres]).query(x[near], distance_upper_bound=reach)
        is_active[near[np.isfinite(distance)]] = True
    active = np.flatnonzero(is_active)
    # the nearest inactive point, where it is within half_width + margin (beyond: inf, no
    # watch point and no margin to report): asked of the active points in the cells near an
    # inactive point within that reach of the band only (the others are farther from all)
    far = half_width + margin
    around = grid.near(x[active], far)
    outside = around[~is_active[around]]
    edge = np.full(len(active), np.inf)
    if len(outside):
        around = grid.near(x[outside], far)
        asked = np.searchsorted(active, around[is_active[around]])
        edge[asked] = cKDTree(x[outside]).query(x[active[asked]], distance_upper_bound=far)[0]
    watch = active[edge <= margin]
    new = active if previous is None else np.setdiff1d(active, previous, assume_unique=True)
    return GaussSets(active, np.zeros(0, np.int64), watch, new, interface)


def coefficient_set(cloud: GaussCloud, rows: StencilRows, active: np.ndarray) -> np.ndarray:
    """The active points and every cloud point their rows read (a ghost as its parent)."""
    r = rows.row_of[active]
    if (r < 0).any():
        raise ValueError("an active band point has no stencil row (build its rows first)")
    mask = np.arange(rows.index.shape[1])[None, :] < rows.length[r][:, None]
    read = np.zeros(cloud.n, bool)
    read[cloud.parent_of(rows.index[r][mask])] = True
    read[active] = True
    return np.flatnonzero(read)


def active_operator(cloud: GaussCloud, rows: StencilRows, active: np.ndarray) -> sp.csr_matrix:
    """The unit Laplacian psi's step applies on the active points (difference form, ghosts
    folded onto their parents, the inactive points' columns dropped: they are not
    stepped), assembled from the cached rows: the matrix whose spectral radius bounds the
    step (:mod:`sphpf.steppers.gauss_band`). Each row is its diagonal then its stepped
    neighbours in row order (a parent read twice stays two entries: their sum is the
    matrix's), written straight into CSR (:func:`_active_csr`)."""
    position = np.full(cloud.n, -1, dtype=np.int64)
    position[active] = np.arange(len(active))
    indptr, indices, data = _active_csr(np.ascontiguousarray(active, dtype=np.int64),
                                        rows.row_of, rows.index, rows.length, rows.lap,
                                        position, cloud.ghost_parent, cloud.n)
    return sp.csr_matrix((data, indices, indptr), shape=(len(active), len(active)))


@njit(cache=True)
def _active_csr(active, row_of, index, length, lap, position, ghost_parent, n):
    """:func:`active_operator`'s CSR arrays: a pass to count each row's stepped
    neighbours, a pass to write them (the diagonal: minus the row's weights summed in row
    order)."""
    size = active.shape[0]
    indptr = np.zeros(size + 1, np.int64)
    for k in range(size):
        r = row_of[active[k]]
        count = 1
        for m in range(length[r]):
            j = index[r, m]
            if position[j if j < n else ghost_parent[j - n]] >= 0:
                count += 1
        indptr[k + 1] = indptr[k] + count
    indices = np.empty(indptr[size], np.int64)
    data = np.empty(indptr[size])
    for k in range(size):
        r = row_of[active[k]]
        diagonal = indptr[k]
        slot = diagonal + 1
        total = 0.0
        for m in range(length[r]):
            weight = lap[r, m]
            total += weight
            j = index[r, m]
            column = position[j if j < n else ghost_parent[j - n]]
            if column >= 0:
                indices[slot] = column
                data[slot] = weight
                slot += 1
        indices[diagonal] = k
        data[diagonal] = -total
    return indptr, indices, data


class SearchedMarks:
    """The band's sets searched afresh at each rebuild by :func:`band_sets` and
    :func:`coefficient_set` (the definition), with :class:`~sphpf.discretization.
    band_marks.BandMarks`' interface: the 3D cloud's (the marks' cell-list loops are
    2D; a 3D rebuild's cost follows the band's size)."""

    def __init__(self, cloud: GaussCloud, half_width: float, margin: float, tol: float,
                 pairs: np.ndarray):
        self.cloud, self.tol, self.pairs = cloud, float(tol), pairs
        self.half_width, self.margin = float(half_width), float(margin)
        self.grid = set_grid(cloud, half_width)
        self.active = np.zeros(cloud.n, bool)

    def update(self, psi: np.ndarray) -> tuple[GaussSets, np.ndarray]:
        before = np.flatnonzero(self.active)
        sets = band_sets(self.cloud, psi, self.tol, self.pairs, self.half_width,
                         self.margin, before, self.grid)
        self.active = np.zeros(self.cloud.n, bool)
        self.active[sets.active] = True
        return sets, np.setdiff1d(before, sets.active, assume_unique=True)

    def coefficient(self, rows: StencilRows, sets: GaussSets, left: np.ndarray) -> np.ndarray:
        return coefficient_set(self.cloud, rows, sets.active)

    def restore(self, sets: GaussSets, rows: StencilRows) -> None:
        self.active = np.zeros(self.cloud.n, bool)
        self.active[sets.active] = True

    def edge_distances(self, ids: np.ndarray) -> np.ndarray:
        """Each point's distance to the nearest inactive point (inf beyond half_width +
        margin)."""
        far = self.half_width + self.margin
        x = self.cloud.x[:self.cloud.n]
        around = self.grid.near(x[ids], far)
        outside = around[~self.active[around]]
        if not len(outside):
            return np.full(len(ids), np.inf)
        return cKDTree(x[outside]).query(x[ids], distance_upper_bound=far)[0]


def with_coefficients(sets: GaussSets, coefficient: np.ndarray) -> GaussSets:
    return GaussSets(sets.active, coefficient, sets.watch, sets.new, sets.interface)


# --------------------------------------------------------------------------- stencil rows


@dataclass
class StencilRows:
    """psi's stencil rows, cached by cloud id: ``row_of[i]`` is point i's row (-1: none);
    row r reads ``index[r, :length[r]]`` (cloud ids, ghosts included, self pair excluded)
    with weights ``dNdx``, ``dNdy`` (and in 3D ``dNdz``; Eq. 19) and ``lap`` (Laplacian,
    difference form);
    ``gershgorin[r] = |L_ii| + sum_j |L_ij|``; ``gamma[r]`` its RBF shape parameter."""

    row_of: np.ndarray
    # int32 ids (a cloud of fewer than 2^31 points): the psi step streams every active
    # row, and the step reads this array itself, not a copy made at each rebuild
    index: np.ndarray = field(default_factory=lambda: np.zeros((0, 1), np.int32))
    dNdx: np.ndarray = field(default_factory=lambda: np.zeros((0, 1)))
    dNdy: np.ndarray = field(default_factory=lambda: np.zeros((0, 1)))
    lap: np.ndarray = field(default_factory=lambda: np.zeros((0, 1)))
    dNdz: np.ndarray = field(default_factory=lambda: np.zeros((0, 1)))  # 3D only
    length: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    gershgorin: np.ndarray = field(default_factory=lambda: np.zeros(0))
    gamma: np.ndarray = field(default_factory=lambda: np.zeros(0))
    count: int = 0
    built_seconds: float = 0.0
    grid: CellGrid | None = None  # the cloud's cells (the crops of :func:`_build`), lazily


def _build(kernel, cloud: GaussCloud, centres: np.ndarray, gamma: float, grid: CellGrid):
    """Interpolants and Laplacian weights of the cloud ids ``centres`` over the cloud (the
    points of the cells near them, in id order: the same neighbours and order as over the
    whole cloud, at a cost that follows the centres)."""
    radius = kernel.h * cloud.spacing
    crop = grid.near(cloud.x[centres], radius * (1.0 + 1e-6))
    points = cloud.x[crop]
    family = FAMILIES[kernel.family]
    interp = build_interpolants(
        kernel.family, cloud.x[centres], points, radius, volume=cloud.volume[crop],
        gamma=gamma if family.uses_gamma else 0.01, degree=kernel.degree, power=kernel.power,
        max_condition=kernel.max_condition,
        max_reproduction_error=kernel.max_reproduction_error)
    lap = laplacian_weights(cloud.x[centres], points, interp, kernel.laplacian)
    return interp, lap, crop[interp.indices]


def _spread_and_bound(indptr, indices, lap, centres):
    """Each row's spread ``sum_j |L_ij| / |L_ii|`` and Gershgorin measure, j != i."""
    counts = np.diff(indptr)
    own = np.repeat(centres, counts)
    off = np.where(indices == own, 0.0, lap)
    starts = indptr[:-1]
    diagonal = np.abs(np.add.reduceat(off, starts)) if len(off) else np.zeros(0)
    absolute = np.add.reduceat(np.abs(off), starts) if len(off) else np.zeros(0)
    return absolute / np.maximum(diagonal, 1e-300), diagonal + absolute


def ensure_stencil_rows(rows: StencilRows, cloud: GaussCloud, ids: np.ndarray,
                        kernel) -> int:
    """Build the rows of the cloud ids ``ids`` that have none yet; return how many. A
    refitted row replaces its first build (a row's spread depends on its own weights)."""
    todo = np.unique(ids[rows.row_of[ids] < 0])
    if not todo.size:
        return 0
    if cloud.size >= 2**31:
        raise ValueError("a Gauss band of 2^31 points or more does not fit int32 row ids")
    start = time.perf_counter()
    if rows.grid is None:
        # cells a hair wider than the support radius: a crop is a centre's cell and the
        # eight around it
        rows.grid = CellGrid(cloud.x, CELL_OVER_REACH * kernel.h * cloud.spacing)
    family = FAMILIES[kernel.family]
    refits = family.uses_gamma and kernel.max_spread is not None
    gamma = float(kernel.gamma) if family.uses_gamma else math.nan
    group = np.arange(len(todo))
    for attempt in range(kernel.refit_steps + 1 if refits else 1):
        interp, lap, columns = _build(kernel, cloud, todo[group], gamma, rows.grid)
        spread, bound = _spread_and_bound(interp.indptr, columns, lap, todo[group])
        _store(rows, todo[group], interp.indptr, columns, interp.dN, lap, bound, gamma)
        if not refits:
            break
        group = group[spread > kernel.max_spread]
        if not len(group) or attempt == kernel.refit_steps:
            break
        gamma *= family.sharper
    rows.built_seconds += time.perf_counter() - start
    return len(todo)


def _store(rows: StencilRows, points: np.ndarray, indptr, columns, dN, lap, bound,
           gamma: float) -> None:
    """Write the rows of ``points`` (CSR over cloud ids) into the padded cache, their self
    pairs dropped; a point that has a row already (a refit) is overwritten in place."""
    counts = np.diff(indptr)
    keep = columns != np.repeat(points, counts)
    kept = np.add.reduceat(keep.astype(np.int64), indptr[:-1]) if len(keep) else counts
    fresh = rows.row_of[points] < 0
    need = rows.count + int(fresh.sum())
    width = int(kept.max())
    # the padded arrays and what each row writes into them (dNdz in 3D only)
    names = ("index", "dNdx", "dNdy", "lap", *(("dNdz",) if len(dN) == 3 else ()))
    values = (columns, dN[0], dN[1], lap, *dN[2:])
    if width > rows.index.shape[1]:
        pad = ((0, 0), (0, width - rows.index.shape[1]))
        for name in names:
            setattr(rows, name, np.pad(getattr(rows, name), pad))
    if need > rows.index.shape[0]:
        extra = max(need, 2 * rows.index.shape[0], 1024) - rows.index.shape[0]
        for name in names:
            setattr(rows, name, np.pad(getattr(rows, name), ((0, extra), (0, 0))))
        rows.length, rows.gershgorin, rows.gamma = (np.pad(a, (0, extra)) for a in (
            rows.length, rows.gershgorin, rows.gamma))
    rows.row_of[points[fresh]] = np.arange(rows.count, need)
    rows.count = need
    r = rows.row_of[points]
    slot = np.repeat(r, kept)
    column = np.arange(int(kept.sum())) - np.repeat(np.cumsum(kept) - kept, kept)
    for name, value in zip(names, values, strict=True):
        array = getattr(rows, name)
        array[r] = 0
        array[slot, column] = value[keep]
    rows.length[r], rows.gershgorin[r], rows.gamma[r] = kept, bound, gamma
