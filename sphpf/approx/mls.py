"""Moving least squares approximants, paper Eqs. 61-80.

With weights ``w_a = w(|x - x_a| / h)`` (cubic spline Eq. 67 or quartic spline Eq. 68,
support radius ``h``), moment matrix ``A = P^T W P`` (Eq. 71) and ``B = P^T W`` (Eq. 72):

    A gamma = p(x)                             (Eq. 78)
    N       = gamma^T B                        (Eq. 76)
    N_k     = gamma_k^T B + gamma^T B_k,  A gamma_k = p_k - A_k gamma   (Eq. 79)

where ``_k`` is the derivative with respect to the evaluation point. The polynomial basis
is written in local coordinates ``s = (x_a - o) / h`` about an origin ``o`` held fixed
while differentiating and then put at the center, so ``p(x_c) = [1, 0, ...]`` and every
matrix entry is of order one.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from sphpf.approx.chunks import over_chunks
from sphpf.approx.linalg import (
    inverse_norm1_estimate,
    lu_factor,
    lu_solve,
    norm1,
    poly_basis,
    poly_basis_gradient_at_origin,
    poly_size,
)

CUBIC_SPLINE = 0
QUARTIC_SPLINE = 1

CHUNK = 512  # centers per thread's task: scratch arrays are allocated once per chunk


@njit(cache=True)
def weight(kind, r):
    """MLS weight w(r) and dw/dr for the normalized distance r (support 1)."""
    if r >= 1.0:
        return 0.0, 0.0
    if kind == CUBIC_SPLINE:  # Eq. 67
        if r <= 0.5:
            return 2.0 / 3.0 - 4.0 * r * r + 4.0 * r * r * r, -8.0 * r + 12.0 * r * r
        return (
            4.0 / 3.0 - 4.0 * r + 4.0 * r * r - 4.0 / 3.0 * r * r * r,
            -4.0 + 8.0 * r - 4.0 * r * r,
        )
    # Eq. 68
    r2 = r * r
    return 1.0 - 6.0 * r2 + 8.0 * r2 * r - 3.0 * r2 * r2, -12.0 * r + 24.0 * r2 - 12.0 * r2 * r


@njit(cache=True, nogil=True)  # nogil: over_chunks runs it on threads
def _build_rows(first, last, centers, points, indptr, indices, h, kind, degree, max_n, N, dN,
                condition):
    """The weights of centers ``first..last-1`` (``build``), with scratch arrays of their own."""
    dim = centers.shape[1]
    m = poly_size(dim, degree)
    basis = np.empty((max_n, m))  # p(s_a) for every support point
    w = np.empty(max_n)
    dw = np.empty((dim, max_n))  # d w_a / d s_k (evaluation point moves)
    moment = np.empty((m, m))[:, :]  # a 2-D view as every dense solve takes (linalg)
    d_moment = np.empty((dim, m, m))
    rhs = np.empty((m, 1 + dim))
    piv = np.empty(m, dtype=np.int64)
    work = np.empty((m, 2))
    dp = np.empty((dim, m))
    s = np.empty(dim)
    for i in range(first, last):
        start = indptr[i]
        n = indptr[i + 1] - start
        moment[:, :] = 0.0
        d_moment[:, :, :] = 0.0
        for a in range(n):
            j = indices[start + a]
            r2 = 0.0
            for k in range(dim):
                s[k] = (points[j, k] - centers[i, k]) / h
                r2 += s[k] * s[k]
            r = np.sqrt(r2)
            wa, dwa = weight(kind, r)
            w[a] = wa
            # w(|s - s_a|) differentiated in s at s = 0: dw/dr * (0 - s_ak) / r.
            for k in range(dim):
                dw[k, a] = -dwa * s[k] / r if r > 0.0 else 0.0
            poly_basis(s, degree, basis[a])
            for q in range(m):
                for t in range(q, m):
                    pq_pt = basis[a, q] * basis[a, t]
                    moment[q, t] += wa * pq_pt
                    for k in range(dim):
                        d_moment[k, q, t] += dw[k, a] * pq_pt
        for q in range(m):
            for t in range(q):
                moment[q, t] = moment[t, q]
                for k in range(dim):
                    d_moment[k, q, t] = d_moment[k, t, q]
        a_norm = norm1(moment)
        if not lu_factor(moment, piv):
            condition[i] = np.inf
            for a in range(n):
                N[start + a] = np.nan
                for k in range(dim):
                    dN[k, start + a] = np.nan
            continue
        condition[i] = a_norm * inverse_norm1_estimate(moment, piv, work)
        # gamma = A^-1 p(0)
        rhs[:, :] = 0.0
        rhs[0, 0] = 1.0
        lu_solve(moment, piv, rhs[:, 0:1])
        # gamma_k = A^-1 (p_k - A_k gamma)   (Eq. 79 with Eq. 78 differentiated)
        poly_basis_gradient_at_origin(dim, degree, dp)
        for k in range(dim):
            for q in range(m):
                acc = dp[k, q]
                for t in range(m):
                    acc -= d_moment[k, q, t] * rhs[t, 0]
                rhs[q, 1 + k] = acc
        lu_solve(moment, piv, rhs[:, 1:])
        for a in range(n):
            p_gamma = 0.0
            for q in range(m):
                p_gamma += basis[a, q] * rhs[q, 0]
            N[start + a] = w[a] * p_gamma
            for k in range(dim):
                p_gamma_k = 0.0
                for q in range(m):
                    p_gamma_k += basis[a, q] * rhs[q, 1 + k]
                # N_k = gamma_k^T B + gamma^T B_k with B_k = P^T W_k; d/dx = (1/h) d/ds
                dN[k, start + a] = (w[a] * p_gamma_k + dw[k, a] * p_gamma) / h


def build(centers, points, volume, indptr, indices, h, *, kind, gamma=None, degree=2,
          power=None):
    """MLS approximants (Eqs. 76, 79) with a polynomial basis of ``degree`` 1 or 2.

    ``volume``, ``gamma`` and ``power`` are not used.
    """
    dim = centers.shape[1]
    nnz = indices.shape[0]
    N = np.empty(nnz)
    dN = np.empty((dim, nnz))
    condition = np.empty(centers.shape[0])
    counts = np.diff(indptr)
    max_n = int(counts.max()) if counts.size else 0
    args = (centers, points, indptr, indices, float(h), kind, int(degree), max_n, N, dN,
            condition)
    over_chunks(_build_rows, centers.shape[0], CHUNK, *args)
    return N, dN, condition
