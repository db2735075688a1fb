"""The narrow band in 3D (issue 30, item 2): the cubic lattice's key grid, its wall ghosts as
mirror index maps, its index sets and the trilinear rows between the band and the domain
particles. The 2D band's design (:mod:`sphpf.discretization.band`) on a key grid
``(nz, ny, nx)``:

- node ``(i, j, k)`` at ``origin + (i, j, k) spacing``, flat id ``(k ny + j) nx + i``; the
  inside nodes fill the domain's box ``[lower, upper]`` with a node on every wall (the
  box's edges must be whole numbers of band spacings), so a wall is an axis plane through
  nodes;
- the wall ghosts are the key grid's padding, ``ceil(kernel.h)`` nodes deep (every node an
  inside node's stencil reads; the coefficient halo's ghosts take their values from inside
  coefficient nodes, not from a stencil of their own): a ghost takes the value of its mirror
  node, reflected across each wall it lies beyond (a pure index map, exact on the lattice),
  with ``signs = -1`` along those axes for the flux ``A``, whose wall-normal component is
  odd (as :func:`sphpf.solvers.sph_pfm3d.flux_signs`);
- the index sets (interface, active, coefficient, watch; :class:`sphpf.discretization.band.
  BandSets`) by 3D distance transforms, as :func:`sphpf.discretization.band.band_sets`;
- U from the domain particles to a node, and the latent heat back, by trilinear rows over
  the domain particles' lattice (``particles=lattice``, of ``m`` band spacings, ``m`` a whole
  number: each band node lies in one particle cell, the rows' weights are positive and sum
  to 1, so their transpose is conservative); cached by node as the 2D band's Eq. 34 rows
  (:class:`sphpf.discretization.band_rows.TransferRows`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy import ndimage

from sphpf import ConfigError, NumericalError
from sphpf.discretization.band import BandSets, interface_mask
from sphpf.discretization.band_rows import TransferRows, store_rows
from sphpf.geometry.solids import AXIS_PLANE_DOMAINS

# a box edge within this many band spacings of a whole number of them is one
WHOLE = 1e-9


@dataclass(frozen=True)
class Lattice3:
    """The dense 3D key grid (module docstring): ``shape = (nz, ny, nx)``, ``cells`` the
    box's edges in spacings (inside nodes ``0..cells`` along each axis after ``pad``
    padding nodes), ``inside`` per node, the wall ghosts ``ghost_ids`` with their mirror
    nodes ``ghost_source`` and flux signs ``ghost_signs`` ``(g, 3)``, each node's cell
    volume inside the box (``spacing^3``, halved on each wall the node lies on) and the walls
    it lies on (``walls``, a bit per axis)."""

    origin: np.ndarray
    spacing: float
    shape: tuple[int, int, int]
    cells: np.ndarray  # (3,) int, along x, y, z
    pad: int
    inside: np.ndarray
    ghost_ids: np.ndarray
    ghost_source: np.ndarray
    ghost_signs: np.ndarray
    volume: np.ndarray
    walls: np.ndarray  # (size,) uint8: bit a set where the node lies on a wall normal to axis a

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    @property
    def nx(self) -> int:
        return self.shape[2]

    @property
    def ny(self) -> int:
        return self.shape[1]

    def indices(self, ids: np.ndarray) -> np.ndarray:
        """``(n, 3)`` integer keys ``(i, j, k)`` of the flat ids, counted from the key grid's
        corner (the padding included)."""
        ids = np.asarray(ids, dtype=np.int64)
        return np.column_stack([ids % self.nx, (ids // self.nx) % self.ny,
                                ids // (self.nx * self.ny)])

    def points(self, ids: np.ndarray | None = None) -> np.ndarray:
        ids = np.arange(self.size) if ids is None else ids
        return self.origin + self.spacing * self.indices(ids)

    def flat(self, i, j, k):
        return (np.asarray(k) * self.ny + np.asarray(j)) * self.nx + np.asarray(i)


def make_lattice3(domain, spacing: float, reach_cells: float) -> Lattice3:
    """The key grid over ``domain``'s box with ``ceil(reach_cells)`` ghost nodes past each
    wall (``reach_cells``: the stencil's radius in spacings); refused in one line when the
    domain's walls are not axis planes or its edges are not whole numbers of spacings."""
    if domain.name not in AXIS_PLANE_DOMAINS:
        raise ConfigError(f"geometry = {domain.name!r} is not allowed for the 3D narrow band: "
                          f"one of {AXIS_PLANE_DOMAINS} (walls on axis planes: mirror index "
                          "maps)")
    lower, upper = (np.asarray(b, dtype=float) for b in domain.bbox)
    edges = (upper - lower) / spacing
    cells = np.rint(edges).astype(np.int64)
    if np.any(np.abs(edges - cells) > WHOLE * np.maximum(edges, 1.0)) or cells.min() < 1:
        raise ConfigError(f"narrow_band.spacing = {spacing:g} is not allowed: the box's edges "
                          f"{(upper - lower).tolist()} must be whole numbers of band spacings "
                          "in 3D (a lattice node on every wall)")
    pad = int(math.ceil(reach_cells * (1.0 - 1e-10)))
    if pad > cells.min():
        raise ConfigError(f"narrow_band.spacing = {spacing:g} is not allowed: the box is "
                          f"{int(cells.min())} band spacings across, fewer than the stencil's "
                          f"radius ({pad}); use a finer narrow_band.spacing")
    n = cells + 1 + 2 * pad  # along x, y, z
    shape = (int(n[2]), int(n[1]), int(n[0]))
    k, j, i = (a.ravel() - pad for a in np.meshgrid(*[np.arange(m) for m in shape],
                                                      indexing="ij"))
    keys = np.column_stack([i, j, k])
    below, above = keys < 0, keys > cells
    mirrored = np.where(below, -keys, np.where(above, 2 * cells - keys, keys))
    inside = ~(below | above).any(axis=1)
    ghost_ids = np.flatnonzero(~inside)
    m = mirrored[ghost_ids] + pad
    ghost_source = (m[:, 2] * shape[1] + m[:, 1]) * shape[2] + m[:, 0]
    ghost_signs = np.where((below | above)[ghost_ids], -1.0, 1.0)
    on_wall = (keys == 0) | (keys == cells)
    volume = np.where(inside, spacing**3 * np.prod(np.where(on_wall, 0.5, 1.0), axis=1), 0.0)
    walls = np.where(inside, on_wall @ np.array([1, 2, 4]), 0).astype(np.uint8)
    return Lattice3(lower - pad * spacing, float(spacing), shape, cells, pad, inside,
                    ghost_ids, ghost_source.astype(np.int64), np.ascontiguousarray(ghost_signs),
                    volume, walls)


def band_sets3(lattice: Lattice3, phase: np.ndarray, tol: float, half_width_cells: float,
               margin_cells: float, halo_cells: float,
               previous: np.ndarray | None = None) -> BandSets:
    """The band around the phase's interface (``phase`` on [0, 1], flat over the key grid),
    the sets of :func:`sphpf.discretization.band.band_sets` in 3D: ``interface`` (phase in
    (tol, 1 - tol) or a 0.5 crossing to a 6-neighbour), ``active`` (inside nodes within
    ``half_width_cells``), ``coefficient`` (active and a halo of ``halo_cells``: inside
    nodes and wall ghosts), ``watch`` (active nodes within ``margin_cells`` of the band's
    edge, where active nodes meet inactive inside ones: a wall is no edge)."""
    shape = lattice.shape
    inside = lattice.inside.reshape(shape)
    interface = interface_mask(phase.reshape(shape), tol) & inside
    if not interface.any():
        raise NumericalError("the narrow band found no interface: the phase has no value in "
                             f"(narrow_band.tol, 1 - narrow_band.tol) = ({tol:g}, {1 - tol:g})")
    grow = int(math.ceil(half_width_cells + halo_cells)) + 2
    where = np.nonzero(interface)
    window = tuple(slice(max(int(w.min()) - grow, 0), min(int(w.max()) + grow + 1, m))
                   for w, m in zip(where, shape, strict=True))
    crop, crop_inside = interface[window], inside[window]
    active = (ndimage.distance_transform_edt(~crop) <= half_width_cells) & crop_inside
    coefficient = ndimage.distance_transform_edt(~active) <= halo_cells * (1.0 + 1e-10)
    edge = ndimage.distance_transform_edt(np.pad(active | ~crop_inside, 1))[1:-1, 1:-1, 1:-1]
    watch = active & (edge <= margin_cells)
    full_edge = np.zeros(shape)
    full_edge[window] = edge

    def ids(mask):
        k, j, i = np.nonzero(mask)
        return np.sort(lattice.flat(i + window[2].start, j + window[1].start,
                                    k + window[0].start)).astype(np.int64)

    active_ids = ids(active)
    new = active_ids if previous is None else np.setdiff1d(active_ids, previous,
                                                           assume_unique=True)
    return BandSets(active_ids, ids(coefficient), ids(watch), full_edge.ravel(), new)


def check_reach3(lattice: Lattice3, radius_cells: int) -> None:
    """Every node an inside node's stencil (of ``radius_cells``) reads lies on the key grid,
    inside or a wall ghost: by construction of the padding; checked, since a miss would
    read another row of the key grid."""
    if radius_cells > lattice.pad:
        raise NumericalError(f"the 3D band's stencil reaches {radius_cells} nodes, past its "
                             f"wall ghost layer of {lattice.pad} (a bug)")


@dataclass(frozen=True)
class Mirrors3:
    """The wall ghosts one band refreshes: ``phi_ghosts`` (with ``phi_sources``) whose
    mirror node is active (only those change when phi steps); ``coefficient_ghosts`` (with
    their sources and flux signs) the active stencils read W^2 and A at; U on the band's
    ghosts are the coefficient ghosts (their sources are active or ring nodes)."""

    phi_ghosts: np.ndarray
    phi_sources: np.ndarray
    coefficient_ghosts: np.ndarray
    coefficient_sources: np.ndarray
    coefficient_signs: np.ndarray


def mirrors3(lattice: Lattice3, sets: BandSets) -> Mirrors3:
    """The :class:`Mirrors3` of the band ``sets``."""
    active = np.zeros(lattice.size, bool)
    active[sets.active] = True
    phi_rows = np.flatnonzero(active[lattice.ghost_source])
    coefficient = np.zeros(lattice.size, bool)
    coefficient[sets.coefficient] = True
    rows = np.flatnonzero(coefficient[lattice.ghost_ids])
    return Mirrors3(lattice.ghost_ids[phi_rows], lattice.ghost_source[phi_rows],
                    lattice.ghost_ids[rows], lattice.ghost_source[rows],
                    np.ascontiguousarray(lattice.ghost_signs[rows]))


def ring3(lattice: Lattice3, sets: BandSets) -> np.ndarray:
    """U on the band's boundary values: the inside coefficient nodes that are not active
    (the active stencils read them, and the coefficient ghosts mirror them); U there comes
    from the domain particles each heat step."""
    read = np.zeros(lattice.size, bool)
    read[sets.coefficient] = True
    read &= lattice.inside
    read[sets.active] = False
    return np.flatnonzero(read)


def feedback_particles3(lattice: Lattice3, sets: BandSets, particle_nodes: np.ndarray,
                        reach_cells: int) -> np.ndarray:
    """The domain particles that take U back from the band (``narrow_band.
    fine_heat_feedback``): those whose node (``particle_nodes``) has every node within
    ``reach_cells`` along each axis active (the walls' mirror images counted, the key grid
    mirrored about its wall nodes). With ``reach_cells`` at least one particle spacing less
    one band spacing, no ring node lies in such a particle's trilinear cells, so the ring's
    donors are never overwritten (explicit interpolation both ways, as on an overlapping
    grid)."""
    cells = lattice.cells
    pad = lattice.pad
    active = np.zeros(lattice.size, bool)
    active[sets.active] = True
    inside = active.reshape(lattice.shape)[pad:pad + cells[2] + 1, pad:pad + cells[1] + 1,
                                           pad:pad + cells[0] + 1]
    deep = ndimage.minimum_filter(inside.astype(np.uint8), size=2 * int(reach_cells) + 1,
                                  mode="mirror").astype(bool)
    k, rest = np.divmod(particle_nodes, lattice.shape[1] * lattice.shape[2])
    j, i = np.divmod(rest, lattice.shape[2])
    return np.flatnonzero(deep[k - pad, j - pad, i - pad])


def feedback_rows3(lattice: Lattice3, nodes: np.ndarray, m: int,
                   average: bool) -> tuple[np.ndarray, np.ndarray]:
    """How the fed particles at band ``nodes`` read the band's U: ``(ids, weights)``, each
    ``(len(nodes), k)``, ``U_d = sum_k weights[d, k] U[ids[d, k]]``. ``average``: the
    trilinear hat of the particle spacing (``m`` band spacings) weighted by the nodes' cell
    volumes, normalised (full weighting: the transpose of the ring's rows, the latent
    deposit's own weights; the inside nodes only, which the walls' even extension makes the
    whole hat's average); else the node itself (injection)."""
    nodes = np.asarray(nodes, dtype=np.int64)
    if not average:
        return nodes[:, None].copy(), np.ones((len(nodes), 1))
    d = np.arange(-(m - 1), m)
    dk, dj, di = (a.ravel() for a in np.meshgrid(d, d, d, indexing="ij"))
    hat = (1 - np.abs(di) / m) * (1 - np.abs(dj) / m) * (1 - np.abs(dk) / m)
    k, rest = np.divmod(nodes, lattice.ny * lattice.nx)
    j, i = np.divmod(rest, lattice.nx)
    K, J, I = k[:, None] + dk, j[:, None] + dj, i[:, None] + di
    valid = (I >= 0) & (I < lattice.nx) & (J >= 0) & (J < lattice.ny) & (K >= 0) & \
        (K < lattice.shape[0])
    ids = np.where(valid, lattice.flat(I, J, K), nodes[:, None])
    weights = np.where(valid, hat * lattice.volume[ids], 0.0)
    weights /= weights.sum(axis=1, keepdims=True)
    return np.ascontiguousarray(ids), np.ascontiguousarray(weights)


def tricubic_rows(lattice: Lattice3, m: int, grid: np.ndarray, n_domain: int):
    """As :func:`trilinear_rows`, but Lagrange-cubic over the 4 particles per axis around
    the node's cell (weights of ``f`` at -1, 0, 1, 2; a donor past a wall is its mirror
    particle, U's even extension): the ring's interpolation to fourth order. Rows sum to 1,
    some weights are negative (interpolation only: the latent heat keeps the trilinear
    rows)."""
    count = np.array(grid.shape[::-1])  # particles along x, y, z

    def lagrange(f):
        return np.stack([-f * (f - 1) * (f - 2) / 6, (f + 1) * (f - 1) * (f - 2) / 2,
                         -(f + 1) * f * (f - 2) / 2, (f + 1) * f * (f - 1) / 6], axis=-1)

    def donors(cell, fraction):
        w = lagrange(fraction)  # (n, 3 axes, 4)
        for a in range(4):
            for b in range(4):
                for c in range(4):
                    p = cell + np.array([c, b, a]) - 1
                    p = np.where(p < 0, -p, np.where(p > count - 1, 2 * (count - 1) - p, p))
                    yield p, w[:, 0, c] * w[:, 1, b] * w[:, 2, a]

    return _cell_rows(lattice, m, grid, n_domain, donors)


def band_margin3(lattice: Lattice3, phase: np.ndarray, sets: BandSets) -> float:
    """Smallest distance from the phase = 0.5 isosurface to the active set's edge (0: it
    left the band), as :func:`sphpf.discretization.band.band_margin`."""
    crossing = interface_mask(phase.reshape(lattice.shape), 0.5).ravel() & lattice.inside
    if not crossing.any():
        return math.nan
    return float(sets.edge_distance[crossing].min() * lattice.spacing)


# --------------------------------------------------------------------------- rows


def particle_lattice(lattice: Lattice3, x: np.ndarray, spacing: float) -> tuple[int, np.ndarray]:
    """The domain particles as a lattice over the band's: ``(m, grid)`` with ``m`` band
    spacings per particle spacing and ``grid[K, J, I]`` the particle at lattice key
    ``(I, J, K)``; refused in one line unless the particles are that lattice."""
    ratio = spacing / lattice.spacing
    m = int(round(ratio))
    if m < 1 or abs(ratio - m) > 1e-9 * ratio or np.any(lattice.cells % m):
        raise ConfigError(f"particles.spacing = {spacing:g} is not allowed for the 3D narrow "
                          f"band: a whole multiple of narrow_band.spacing = {lattice.spacing:g} "
                          f"that divides the box's {lattice.cells.tolist()} band spacings "
                          "(the trilinear rows between the aligned lattices)")
    lower = lattice.origin + lattice.pad * lattice.spacing
    s = (x - lower) / spacing
    keys = np.rint(s).astype(np.int64)
    count = lattice.cells // m + 1
    if np.abs(s - keys).max() > 1e-6 or len(x) != int(np.prod(count)) or \
            keys.min() < 0 or (keys > count - 1).any():
        raise ConfigError(f"particles.spacing = {spacing:g} is not allowed for the 3D narrow "
                          "band: the domain particles must be the box's lattice of that "
                          "spacing (particles=lattice), the trilinear rows' cells")
    grid = np.full((count[2], count[1], count[0]), -1, dtype=np.int64)
    grid[keys[:, 2], keys[:, 1], keys[:, 0]] = np.arange(len(x))
    if (grid < 0).any():
        raise ConfigError(f"particles.spacing = {spacing:g} is not allowed for the 3D narrow "
                          "band: the domain particles must be the box's lattice of that "
                          "spacing (particles=lattice), the trilinear rows' cells")
    return m, grid


def trilinear_rows(lattice: Lattice3, m: int, grid: np.ndarray, n_domain: int):
    """The row cache (:class:`sphpf.discretization.band_rows.TransferRows`) and the
    function ``transfer(ids)`` that builds the rows of the inside nodes ``ids`` that have
    none yet: trilinear over the particle cell holding the node (weights ``(1 - f)`` or
    ``f`` per axis, ``f = (key mod m) / m``; a node on the far wall takes the last cell at
    ``f = 1``). Each row sums to 1 (exactly for m a power of 2)."""

    def donors(cell, fraction):
        for corner in range(8):
            bits = np.array([(corner >> a) & 1 for a in range(3)])
            yield cell + bits, np.prod(np.where(bits, fraction, 1.0 - fraction), axis=1)

    return _cell_rows(lattice, m, grid, n_domain, donors)


def _cell_rows(lattice: Lattice3, m: int, grid: np.ndarray, n_domain: int, donors):
    """The row cache and ``transfer(ids)`` of a scheme over the particle cell holding each
    node: ``donors(cell, fraction)`` yields each donor's particle keys ``(n, 3)`` and weights
    ``(n,)`` from the cell's keys and the node's fraction ``(key mod m) / m`` along x, y, z
    (a repeated donor, a mirror past a wall, adds up)."""
    rows = TransferRows(np.full(lattice.size, -1, dtype=np.int64))
    last_cell = np.array(grid.shape[::-1]) - 2  # along x, y, z

    def transfer(ids) -> int:
        ids = np.asarray(ids, dtype=np.int64)
        todo = ids[rows.row_of[ids] < 0]
        if not todo.size:
            return 0
        keys = lattice.indices(todo) - lattice.pad
        cell = np.minimum(keys // m, last_cell)
        columns, weights = [], []
        for p, weight in donors(cell, (keys - cell * m) / m):
            columns.append(grid[p[:, 2], p[:, 1], p[:, 0]])
            weights.append(weight)
        matrix = sp.coo_matrix((np.column_stack(weights).ravel(),
                                (np.repeat(np.arange(len(todo)), len(weights)),
                                 np.column_stack(columns).ravel())),
                               shape=(len(todo), n_domain)).tocsr()
        matrix.sum_duplicates()
        matrix.eliminate_zeros()
        matrix.sort_indices()
        store_rows(rows, todo, matrix)
        return len(todo)

    return rows, transfer
