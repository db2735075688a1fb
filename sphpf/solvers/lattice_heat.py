"""The heat sweep of lattice domain particles as one stencil on a padded grid.

On a regular lattice whose zero-flux ghosts are lattice points too (the mirror ghosts of a
box), every row of the Laplacian (Eq. 22, or its corrected weights) has the same offsets and
the same weights: the kernel's support around each particle is a full lattice patch, ghosts
included. The CSR sweep then streams an index and a weight per pair (12 bytes) to apply
one stencil; here the field is scattered onto the grid once per sweep and the stencil is
applied by cell offsets, so a sweep moves little more than the field itself.

:func:`lattice_stencil` finds the stencil and proves it is the operator: it returns ``None``
unless every point sits on one lattice and every domain row carries the reference row's
offsets with its weights within ``rtol`` of the largest weight. The sweep is then the CSR
sweep to round-off (``tests/test_lattice_heat.py`` compares both on the scenes' particles).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange


@dataclass(frozen=True)
class LatticeStencil:
    """The Laplacian of lattice particles as cell offsets on a padded ``nx`` x ``ny`` grid.

    ``cell_of``: (n_points,) each point's cell (domain particles, then ghosts);
    ``offsets``/``weights``: the stencil's cell offsets (the centre excluded) and weights;
    ``rows``: the domain rows that are the stencil (every offset, each weight within
    ``rtol`` of it); ``other_rows``: the rest (corners whose supports miss a ghost), swept
    over their CSR rows; ``deviation``: the largest difference of a stencil row's weight.
    """

    cell_of: np.ndarray
    offsets: np.ndarray
    weights: np.ndarray
    rows: np.ndarray
    other_rows: np.ndarray
    nx: int
    ny: int
    deviation: float

    @property
    def size(self) -> int:
        return self.nx * self.ny


@njit(cache=True)
def _row_deviations(cell_x, cell_y, indptr, indices, weights, slot, reach, reference):
    """Each domain row's largest ``|w_row - w_reference|`` over the reference's offsets, or
    inf when the row has an offset the reference lacks, lacks one it has, or holds one
    twice."""
    width = 2 * reach + 1
    n = indptr.shape[0] - 1
    dense = np.zeros(reference.shape[0])
    seen = np.zeros(reference.shape[0], dtype=np.bool_)
    deviation = np.zeros(n)
    for i in range(n):
        dense[:] = 0.0
        seen[:] = False
        worst = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            dx = cell_x[j] - cell_x[i]
            dy = cell_y[j] - cell_y[i]
            if dx == 0 and dy == 0:
                continue  # the centre: (T_i - T_i) carries no weight
            k = slot[(dy + reach) * width + dx + reach] if abs(dx) <= reach and \
                abs(dy) <= reach else -1
            if k < 0 or seen[k]:
                worst = np.inf
                break
            seen[k] = True
            dense[k] = weights[p]
        for k in range(reference.shape[0]):
            if not seen[k]:
                worst = np.inf
                break
            worst = max(worst, abs(dense[k] - reference[k]))
        deviation[i] = worst
    return deviation


def lattice_stencil(points: np.ndarray, n_domain: int, indptr: np.ndarray,
                    indices: np.ndarray, weights: np.ndarray, spacing: float,
                    rtol: float = 1e-9) -> LatticeStencil | None:
    """The operator ``sum_j weights_ij (f_j - f_i)`` of the rows ``indptr``/``indices``
    over ``points`` (domain particles then ghosts) as one lattice stencil, or ``None`` when
    it is not one: points off a lattice of ``spacing``, or fewer than half of the rows the
    stencil of an interior row within ``rtol`` of its largest weight."""
    if n_domain == 0 or len(points) == 0:
        return None
    origin = points.min(axis=0)
    scaled = (points - origin) / spacing
    cells = np.rint(scaled)
    if np.abs(scaled - cells).max() > 1e-6:
        return None
    cell_x, cell_y = cells[:, 0].astype(np.int64), cells[:, 1].astype(np.int64)
    nx, ny = int(cell_x.max()) + 1, int(cell_y.max()) + 1
    cell_of = cell_y * nx + cell_x
    if len(np.unique(cell_of)) != len(points):
        return None  # two points in one cell
    # the reference: of the rows with the most entries, the one nearest the particles'
    # centroid (an interior row: wall rows of some families differ)
    counts = np.diff(indptr)
    fullest = np.flatnonzero(counts == counts.max())
    centroid = points[:n_domain].mean(axis=0)
    row = int(fullest[np.argmin(((points[fullest] - centroid) ** 2).sum(axis=1))])
    columns = indices[indptr[row]:indptr[row + 1]]
    dx, dy = cell_x[columns] - cell_x[row], cell_y[columns] - cell_y[row]
    centre = (dx == 0) & (dy == 0)
    dx, dy = dx[~centre], dy[~centre]
    reference = np.ascontiguousarray(weights[indptr[row]:indptr[row + 1]][~centre],
                                     dtype=np.float64)
    reach = int(max(np.abs(dx).max(initial=0), np.abs(dy).max(initial=0)))
    width = 2 * reach + 1
    slot = np.full(width * width, -1, dtype=np.int64)
    slot[(dy + reach) * width + dx + reach] = np.arange(len(reference))
    deviation = _row_deviations(cell_x, cell_y, indptr.astype(np.int64),
                                indices.astype(np.int64), weights.astype(np.float64), slot,
                                reach, reference)
    matches = deviation <= rtol * np.abs(reference).max()
    if matches.sum() < 0.5 * n_domain:
        return None
    return LatticeStencil(cell_of=cell_of, offsets=dy * nx + dx, weights=reference,
                          rows=np.flatnonzero(matches), other_rows=np.flatnonzero(~matches),
                          nx=nx, ny=ny, deviation=float(deviation[matches].max()))


def heat_sweep(stencil: LatticeStencil | None) -> str:
    """How a run sweeps its heat equation, for its log and result attributes."""
    if stencil is None:
        return "csr rows"
    return (f"lattice stencil of {len(stencil.offsets)} offsets on {len(stencil.rows)} rows "
            f"(within {stencil.deviation:.2g} of it), csr on {len(stencil.other_rows)}")


@njit(cache=True, parallel=True)
def scatter_to_grid(field, cell_of, grid):
    """``grid[cell_of[p]] = field[p]`` for every point (domain particles and ghosts)."""
    for p in prange(cell_of.shape[0]):
        grid[cell_of[p]] = field[p]


@njit(cache=True, parallel=True)
def heat_advance_stencil(grid, cell_of, rows, offsets, weights, dt, diffusivity, T_new):
    """``T_new = T + dt D lap T`` on the stencil's ``rows``, T read from ``grid``
    (:func:`scatter_to_grid`): KR4's diffusion, as ``band.heat_advance_uniform``."""
    for m in prange(rows.shape[0]):
        i = rows[m]
        c = cell_of[i]
        T_i = grid[c]
        heat = 0.0
        for k in range(offsets.shape[0]):
            heat += weights[k] * (grid[c + offsets[k]] - T_i)
        T_new[i] = T_i + dt * diffusivity * heat


@njit(cache=True)
def heat_advance_rows(T, rows, indptr, indices, lap, dt, diffusivity, T_new):
    """The same on the other ``rows`` (a few, at the corners), over their CSR rows."""
    for m in range(rows.shape[0]):
        i = rows[m]
        T_i = T[i]
        heat = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            heat += lap[p] * (T[indices[p]] - T_i)
        T_new[i] = T_i + dt * diffusivity * heat


def advance(stencil: LatticeStencil, T, indptr, indices, lap, dt, diffusivity, grid, T_new):
    """One heat sweep ``T_new = T + dt D lap T`` over every domain row (``grid``: scratch
    of ``stencil.size``)."""
    scatter_to_grid(T, stencil.cell_of, grid)
    heat_advance_stencil(grid, stencil.cell_of, stencil.rows, stencil.offsets,
                         stencil.weights, dt, diffusivity, T_new)
    heat_advance_rows(T, stencil.other_rows, indptr, indices, lap, dt, diffusivity, T_new)
