"""Eq. 34 between the domain particles and the narrow band's lattice nodes
(:mod:`sphpf.discretization.band`): the cached rows that bring T to a node (MLS-S4 over
the domain particles, ghosts folded in, each row summing to 1, so their transpose carries
the latent heat back conservatively).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from sphpf.approx import build_interpolants
from sphpf.discretization.band import Lattice
from sphpf.neighbors import CELL_OVER_REACH, CellGrid

#: Eq. 34's family for T at band nodes: MLS-S4 (as the tip probes), whose rows at points
#: between particles stay close to positive; near-flat RBF rows can oscillate there
TRANSFER_FAMILY = "mls_s4"
TRANSFER_H = 2.5  # its support radius, in domain particle spacings


@dataclass
class TransferRows:
    """Eq. 34 rows from the domain particles to band nodes, cached by lattice key:
    ``row_of[g]`` is node g's row (-1: not built), ``index``/``weight`` are padded rows
    (weights 0 in the padding) over domain particles, ghosts folded in, each summing to 1."""

    row_of: np.ndarray
    index: np.ndarray = field(default_factory=lambda: np.zeros((0, 1), np.int64))
    weight: np.ndarray = field(default_factory=lambda: np.zeros((0, 1)))
    count: int = 0
    built_seconds: float = 0.0


def transfer_rows(lattice: Lattice, disc):
    """The Eq. 34 row cache of a band over the discretization ``disc`` and the function
    ``transfer(ids)`` that builds the rows of the nodes ``ids`` that have none yet."""
    points = np.vstack([disc.particles.x, disc.ghosts.x])
    point_volume = np.concatenate([disc.particles.volume,
                                   disc.particles.volume[disc.ghosts.parent]])
    ghost_matrix = disc.ops.ghost_map()
    rows = TransferRows(np.full(lattice.size, -1, dtype=np.int64))
    # cells a hair wider than the support radius: a crop is a node's cell and the eight
    # around it
    grid = CellGrid(points, CELL_OVER_REACH * TRANSFER_H * disc.particles.spacing)

    def transfer(ids) -> int:
        return ensure_rows(rows, lattice, ids, disc.particles.x, points, ghost_matrix,
                           point_volume, disc.particles.spacing, grid)

    return rows, transfer


def ensure_rows(rows: TransferRows, lattice: Lattice, ids: np.ndarray, domain_x: np.ndarray,
                points: np.ndarray, ghost_matrix: sp.csr_matrix, volume: np.ndarray,
                spacing: float, grid: CellGrid | None = None) -> int:
    """Build the rows of the nodes ``ids`` that have none yet; return how many were built.
    With ``grid`` (a :class:`sphpf.neighbors.CellGrid` of ``points``) the neighbour search
    runs over the points near the nodes only (ascending ids: the same neighbours in the same
    order, so the same rows bit for bit), so its cost follows the nodes, not the domain."""
    todo = ids[rows.row_of[ids] < 0]
    if not todo.size:
        return 0
    start = time.perf_counter()
    n = len(domain_x)
    radius = TRANSFER_H * spacing
    near = np.arange(len(points)) if grid is None else \
        grid.near(lattice.points(todo), radius * (1.0 + 1e-6))
    interp = build_interpolants(TRANSFER_FAMILY, lattice.points(todo), points[near],
                                radius, volume=volume[near])
    full = sp.csr_matrix((interp.N, near[interp.indices], interp.indptr),
                         shape=(len(todo), points.shape[0]))
    folded = (full[:, :n] + full[:, n:] @ ghost_matrix).tocsr()
    folded.eliminate_zeros()
    # each row's entries in column order: scipy orders a sum's entries per matrix (sorted
    # only where both terms are), so a row's order, and its round-off in Eq. 34's sums,
    # would depend on the other nodes of its batch; sorted, a node's row is the same
    # whatever batch builds it (a resumed run builds every row in one)
    folded.sort_indices()
    sums = np.asarray(folded.sum(axis=1)).ravel()
    folded = sp.diags(1.0 / sums) @ folded  # rows sum to 1: exact latent-heat balance
    folded = folded.tocsr()
    folded.sort_indices()
    store_rows(rows, todo, folded)
    rows.built_seconds += time.perf_counter() - start
    return len(todo)


def store_rows(rows: TransferRows, todo: np.ndarray, folded: sp.csr_matrix) -> None:
    """Append the rows ``folded`` (CSR, one per node of ``todo``, sorted columns) to the
    padded cache ``rows`` and point ``row_of`` at them (the 3D band's trilinear rows are
    stored by it too: :mod:`sphpf.discretization.band3d`)."""
    width = int(np.diff(folded.indptr).max())
    if width > rows.index.shape[1]:
        rows.index = np.pad(rows.index, ((0, 0), (0, width - rows.index.shape[1])))
        rows.weight = np.pad(rows.weight, ((0, 0), (0, width - rows.weight.shape[1])))
    need = rows.count + len(todo)
    if need > rows.index.shape[0]:
        capacity = max(need, 2 * rows.index.shape[0], 1024)
        rows.index = np.pad(rows.index, ((0, capacity - rows.index.shape[0]), (0, 0)))
        rows.weight = np.pad(rows.weight, ((0, capacity - rows.weight.shape[0]), (0, 0)))
    counts = np.diff(folded.indptr)
    slot = np.repeat(np.arange(len(todo)), counts) + rows.count
    column = np.arange(folded.nnz) - np.repeat(folded.indptr[:-1], counts)
    rows.index[rows.count:need] = 0
    rows.weight[rows.count:need] = 0.0
    rows.index[slot, column] = folded.indices
    rows.weight[slot, column] = folded.data
    rows.row_of[todo] = np.arange(rows.count, need)
    rows.count = need
