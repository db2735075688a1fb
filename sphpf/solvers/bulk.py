"""Blocks of particles for the bulk shortcut of :mod:`sphpf.solvers.sph_pfm` (issue 10).

Where psi and every neighbour hold one of the model's wells (0 or 1; phi = -1 or 1), Eq. 37's
right-hand side is exactly zero: such rows take the heat step only. Row by row that needs a
look at every neighbour, twice (are the neighbours' values equal; are the neighbours
level). A *block* (``BLOCK`` consecutive particles: a patch, the particles being in Morton
order) whose values and its neighbour blocks' values all equal one well is level as a whole
without the first look; a block whose neighbour blocks have only level rows (and that reads
no ghost) is flat as a whole without the second. ``state`` codes a block's values: 1 all at
the low well, 2 all at the high well, 0 otherwise. Default job at t = 0.1: 78 % of the rows
level, 53 % of the 1,290 blocks level by ``state``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

BLOCK = 64  # particles a block


@dataclass(frozen=True)
class Blocks:
    """The neighbour blocks of each block (CSR, itself included) and which blocks read a
    ghost point (those are never level as a whole: a ghost's value is a map of others)."""

    size: int
    indptr: np.ndarray
    indices: np.ndarray
    reads_ghost: np.ndarray

    @property
    def count(self) -> int:
        return len(self.indptr) - 1


def blocks_of(n_domain: int, indptr: np.ndarray, indices: np.ndarray,
              size: int = BLOCK) -> Blocks:
    """The block structure of a particle stencil (rows ``0..n_domain-1``)."""
    block_indptr, block_indices, reads_ghost = _neighbour_blocks(n_domain, indptr, indices,
                                                                 size)
    return Blocks(size, block_indptr, block_indices, reads_ghost)


@njit(cache=True)
def _visit_blocks(n_domain, indptr, indices, size, block_indptr, block_indices, reads_ghost):
    """Counts each block's distinct neighbour blocks into ``block_indptr[b + 1]``, or, given
    the final ``block_indptr``, lists them into ``block_indices``."""
    count = reads_ghost.shape[0]
    fill = block_indices.shape[0] > 0
    seen = np.full(count, -1, dtype=np.int64)  # the last block that listed each block
    for b in range(count):
        at = block_indptr[b]
        for i in range(b * size, min(n_domain, (b + 1) * size)):
            for p in range(indptr[i], indptr[i + 1]):
                j = indices[p]
                if j >= n_domain:
                    reads_ghost[b] = True
                elif seen[j // size] != b:
                    seen[j // size] = b
                    if fill:
                        block_indices[at] = j // size
                        at += 1
                    else:
                        block_indptr[b + 1] += 1


def _neighbour_blocks(n_domain, indptr, indices, size):
    count = (n_domain + size - 1) // size
    reads_ghost = np.zeros(count, dtype=np.bool_)
    counts = np.zeros(count + 1, dtype=np.int64)
    _visit_blocks(n_domain, indptr, indices, size, counts, np.empty(0, np.int32), reads_ghost)
    block_indptr = np.cumsum(counts)
    block_indices = np.empty(block_indptr[-1], dtype=np.int32)
    _visit_blocks(n_domain, indptr, indices, size, block_indptr, block_indices, reads_ghost)
    return block_indptr, block_indices, reads_ghost


@njit(cache=True, parallel=True)
def block_states(values, n_domain, size, low, high, state):
    """``state[b]``: 1 if every value of block b equals ``low``, 2 if ``high``, else 0."""
    for b in prange(state.shape[0]):
        first = values[b * size]
        code = 1 if first == low else (2 if first == high else 0)
        for i in range(b * size + 1, min(n_domain, (b + 1) * size)):
            if code == 0:
                break
            if values[i] != first:
                code = 0
        state[b] = code


@njit(cache=True, inline="always")
def neighbours_match(flags, indptr, indices, b):
    """Every neighbour block of ``b`` (itself included) carries ``flags[b]``, non-zero."""
    own = flags[b]
    if own == 0:
        return False
    for q in range(indptr[b], indptr[b + 1]):
        if flags[indices[q]] != own:
            return False
    return True
