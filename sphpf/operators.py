"""Discrete operators over CSR interpolants (Numba, parallel over centers).

Collocation operators (gradient, Laplacian) need the centers to be the points
themselves, so that ``f_i`` is known at the center; interpolation works to any points.

- gradient in difference form, Eq. 19 (also 59, 82): ``sum_j (f_j - f_i) grad N_ij``
- Brookshaw Laplacian, Eq. 22 (60, 83): ``sum_j B_ij (f_j - f_i)`` with
  ``B_ij = 2 r_ji . grad N_ij / |r_ji|^2``, ``r_ji = x_j - x_i``
- variable coefficient, DESIGN note 2 (the consistent form of Eqs. 37-38):
  ``sum_j (c_i + c_j) / 2 * B_ij (f_j - f_i)``, which is Eq. 22 for constant c = 1
- interpolation, Eq. 34: ``sum_j N_ij f_j``

All kernels write into ``out`` so the time loops allocate nothing per step.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numba import njit, prange


@njit(cache=True, parallel=True)
def brookshaw_weights(centers, points, indptr, indices, dN, out):
    """``out[p] = 2 r_ji . grad N_ij / |r_ji|^2`` (zero for coincident points)."""
    n, dim = centers.shape
    for i in prange(n):
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            dot = 0.0
            r2 = 0.0
            for k in range(dim):
                rk = points[j, k] - centers[i, k]
                dot += rk * dN[k, p]
                r2 += rk * rk
            out[p] = 2.0 * dot / r2 if r2 > 0.0 else 0.0


@njit(cache=True, parallel=True)
def gradient(f, indptr, indices, dN, out):
    """Eq. 19: ``out[k, i] = sum_j (f_j - f_i) dN_k,ij``."""
    dim = dN.shape[0]
    n = indptr.shape[0] - 1
    for i in prange(n):
        fi = f[i]
        for k in range(dim):
            acc = 0.0
            for p in range(indptr[i], indptr[i + 1]):
                acc += (f[indices[p]] - fi) * dN[k, p]
            out[k, i] = acc


@njit(cache=True, parallel=True)
def laplacian(f, indptr, indices, brookshaw, out):
    """Eq. 22: ``out[i] = sum_j B_ij (f_j - f_i)``."""
    n = indptr.shape[0] - 1
    for i in prange(n):
        fi = f[i]
        acc = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            acc += brookshaw[p] * (f[indices[p]] - fi)
        out[i] = acc


@njit(cache=True, parallel=True)
def laplacian_variable(f, coef, indptr, indices, brookshaw, out):
    """div(c grad f), DESIGN note 2: ``out[i] = sum_j (c_i + c_j)/2 B_ij (f_j - f_i)``."""
    n = indptr.shape[0] - 1
    for i in prange(n):
        fi = f[i]
        ci = coef[i]
        acc = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            acc += 0.5 * (ci + coef[j]) * brookshaw[p] * (f[j] - fi)
        out[i] = acc


@njit(cache=True, parallel=True)
def interpolate(f, indptr, indices, N, out):
    """Eq. 34: ``out[i] = sum_j N_ij f_j``."""
    n = indptr.shape[0] - 1
    for i in prange(n):
        acc = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            acc += N[p] * f[indices[p]]
        out[i] = acc


def laplacian_matrix(indptr, indices, brookshaw, n_points: int) -> sp.csr_matrix:
    """The Brookshaw Laplacian as a sparse matrix L with ``L f = laplacian(f)``.

    Off-diagonal entries are ``B_ij``; the diagonal is ``-sum_j B_ij``. Used for the
    stability analysis and implicit steps, never inside explicit time loops.
    """
    n = indptr.shape[0] - 1
    rows = np.repeat(np.arange(n), np.diff(indptr))
    off = sp.csr_matrix((brookshaw, (rows, indices)), shape=(n, n_points))
    diag = np.asarray(off.sum(axis=1)).ravel()
    return (off - sp.diags(diag, shape=(n, n_points))).tocsr()
