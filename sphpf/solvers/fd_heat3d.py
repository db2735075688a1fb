"""The 3D finite-difference heat baseline: the 7-point Laplacian on the cell centres of a
box, a reference for the particle runs of scene ``heat`` that owes them nothing.

Cell-centred finite volumes: ``(L T)_i = sum_j (T_j - T_i) / dx^2`` over the face
neighbours ``j`` that are fluid cells. A face on the box's boundary carries no flux (zero
flux, second order at cell centres: the box mode ``prod_k cos(pi (x_k - x0) / L)`` is an
exact eigenvector, with eigenvalue ``-3 (2 - 2 cos(pi dx / L)) / dx^2``). A mask of solid
cells (a cavity) closes the faces between fluid and solid cells: a staircase wall, first
order in ``dx`` for a curved one. The matrix is stepped by
:func:`sphpf.solvers.linear.forward_euler`, as the particle operator is.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


def cell_centres(lower: np.ndarray, upper: np.ndarray, cells: int) -> tuple[np.ndarray, float]:
    """``cells^3`` cell centres of the cube ``[lower, upper]`` (x fastest) and the cell size."""
    dx = float(upper[0] - lower[0]) / cells
    line = (np.arange(cells) + 0.5) * dx
    z, y, x = np.meshgrid(line + lower[2], line + lower[1], line + lower[0], indexing="ij")
    return np.column_stack([x.ravel(), y.ravel(), z.ravel()]), dx


def seven_point_laplacian(cells: int, dx: float, fluid: np.ndarray | None = None
                          ) -> sp.csr_matrix:
    """The 7-point zero-flux Laplacian on the fluid cells (``fluid``: a mask over the
    ``cells^3`` centres of :func:`cell_centres`; None: all), as a matrix on them."""
    n = cells**3
    fluid = np.ones(n, dtype=bool) if fluid is None else fluid
    index = np.arange(n).reshape(cells, cells, cells)  # [z, y, x]
    rows, cols = [], []
    for axis in range(3):
        lo = np.take(index, np.arange(cells - 1), axis=axis).ravel()
        hi = np.take(index, np.arange(1, cells), axis=axis).ravel()
        open_face = fluid[lo] & fluid[hi]  # a face between two fluid cells carries flux
        rows += [lo[open_face], hi[open_face]]
        cols += [hi[open_face], lo[open_face]]
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    off = sp.csr_matrix((np.full(len(rows), 1.0 / dx**2), (rows, cols)), shape=(n, n))
    matrix = off - sp.diags(np.asarray(off.sum(axis=1)).ravel())
    keep = np.flatnonzero(fluid)
    return sp.csr_matrix(matrix[keep][:, keep])
