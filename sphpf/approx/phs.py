"""Polyharmonic spline RBF-FD interpolants, ``phi(r) = r^power`` (power 3, 5 or 7), with
polynomial augmentation of degree 2-4: the shape-parameter-free RBF-FD of Flyer, Fornberg,
Barnett and Bayona (J. Comput. Phys. 321, 2016, "On the role of polynomials in RBF-FD
approximations: I").

The local system is the augmented one of the paper's Eqs. 52-57, as in :mod:`sphpf.approx.rbf`,

    G = [[R, P], [P^T, 0]],  R_ab = |s_a - s_b|^power,  P_aq = p_q(s_a),

in local coordinates ``s = (x - x_c) / h``; ``N`` and ``dN/dx_k`` are the first n rows of
``G^-1 [R(0) p(0); dR/ds_k(0) dp/ds_k(0)]`` (G is symmetric), ``d/dx = (1/h) d/ds``.

Why no shape parameter: ``r^power`` is homogeneous, so scaling the coordinates by h multiplies
R by ``h^-power`` and the weights do not change (the polynomial block keeps the system
unisolvent). The accuracy comes from the polynomials: with degree m the gradient's error is
O(spacing^m) on a stencil of fixed size in spacings (Flyer et al. 2016, Sec. 4), and the
spline's power only smooths the weights. ``r^power`` with odd power is conditionally positive
definite of order (power + 1) / 2, so G is non-singular on any unisolvent stencil when the
degree is at least (power - 1) / 2 (r^7 needs degree >= 3). Flyer et al. take about twice as
many stencil points as polynomial terms; here the stencil is every point within the support
radius ``h`` (the CSR radius search the other families use, so the stencil is symmetric on a
lattice and its size is checked before the build, :func:`sphpf.budget.basis_terms`).

In scaled coordinates the entries are O(1) (|s_a - s_b| <= 2) and the condition numbers
modest; a system above ``rbf.EXTENDED_ABOVE`` is still solved in double-double as RBF-GE's.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from sphpf.approx.linalg import (
    dd_lu_factor,
    dd_lu_solve,
    inverse_norm1_estimate,
    lu_factor,
    lu_solve,
    norm1,
    poly_basis,
    poly_basis_gradient_at_origin,
    poly_size,
)
from sphpf.approx.rbf import EXTENDED_ABOVE

#: the odd powers of the spline r^power, and the least polynomial degree each needs (its
#: order of conditional positive definiteness minus one)
POWERS = (3, 5, 7)
DEGREES = (2, 3, 4)


def least_degree(power: int) -> int:
    """The smallest augmentation degree that keeps the system non-singular for r^power."""
    return (power - 1) // 2


CHUNK = 256  # centers per parallel task: scratch arrays are allocated once per chunk


@njit(cache=True)
def spline(r2, power):
    """r^power and (1/r) d/dr r^power = power r^(power - 2), as functions of r^2."""
    r = math.sqrt(r2)
    return r2 * r ** (power - 2), power * r ** (power - 2)


@njit(cache=True, parallel=True)
def _build(centers, points, indptr, indices, h, power, degree, max_n, extended_above, N, dN,
           condition):
    n_centers, dim = centers.shape
    m = poly_size(dim, degree)
    n_chunks = (n_centers + CHUNK - 1) // CHUNK
    for chunk in prange(n_chunks):
        big = max_n + m
        g_full = np.empty((big, big))
        g_copy_full = np.empty(big * big)  # flat: reshaped, C-contiguous (linalg)
        g_lo_full = np.empty(big * big)
        rhs_lo_full = np.empty((big, 1 + dim))
        rhs_full = np.empty((big, 1 + dim))
        piv_full = np.empty(big, dtype=np.int64)
        work_full = np.empty((big, 2))
        s = np.empty((max_n, dim))
        p = np.empty(m)
        dp = np.empty((dim, m))
        for i in range(chunk * CHUNK, min(n_centers, (chunk + 1) * CHUNK)):
            start = indptr[i]
            n = indptr[i + 1] - start
            size = n + m
            g = g_full[:size, :size]
            rhs = rhs_full[:size]
            piv = piv_full[:size]
            work = work_full[:size]
            g[:, :] = 0.0
            rhs[:, :] = 0.0
            for a in range(n):
                j = indices[start + a]
                for k in range(dim):
                    s[a, k] = (points[j, k] - centers[i, k]) / h
            for a in range(n):
                for b in range(a + 1, n):  # phi(0) = 0: the diagonal stays zero
                    r2 = 0.0
                    for k in range(dim):
                        d = s[a, k] - s[b, k]
                        r2 += d * d
                    phi, _ = spline(r2, power)
                    g[a, b] = phi
                    g[b, a] = phi
                poly_basis(s[a], degree, p)
                for q in range(m):
                    g[a, n + q] = p[q]
                    g[n + q, a] = p[q]
                # Right-hand sides at the center s = 0: phi(|s_a|) and
                # d/ds_k phi(|s - s_a|) = (1/r dphi/dr) (s_k - s_ak) = -(1/r dphi/dr) s_ak.
                r2 = 0.0
                for k in range(dim):
                    r2 += s[a, k] * s[a, k]
                phi, dphi_r = spline(r2, power)
                rhs[a, 0] = phi
                for k in range(dim):
                    rhs[a, 1 + k] = -dphi_r * s[a, k]
            rhs[n, 0] = 1.0  # p(0) = [1, 0, ...]
            poly_basis_gradient_at_origin(dim, degree, dp)
            for k in range(dim):
                for q in range(m):
                    rhs[n + q, 1 + k] = dp[k, q]
            g_norm = norm1(g)
            g_copy = g_copy_full[:size * size].reshape((size, size))
            g_copy[:, :] = g
            if not lu_factor(g, piv):
                condition[i] = np.inf
                for a in range(n):
                    N[start + a] = np.nan
                    for k in range(dim):
                        dN[k, start + a] = np.nan
                continue
            condition[i] = g_norm * inverse_norm1_estimate(g, piv, work)
            if condition[i] > extended_above:
                # Too ill-conditioned for double elimination (a near-degenerate stencil):
                # redo it in double-double, as rbf.py does.
                g_lo = g_lo_full[:size * size].reshape((size, size))
                rhs_lo = rhs_lo_full[:size]
                g_lo[:, :] = 0.0
                rhs_lo[:, :] = 0.0
                dd_lu_factor(g_copy, g_lo, piv)
                dd_lu_solve(g_copy, g_lo, piv, rhs, rhs_lo)
                for a in range(size):
                    for c in range(1 + dim):
                        rhs[a, c] += rhs_lo[a, c]
            else:
                lu_solve(g, piv, rhs)
            for a in range(n):
                N[start + a] = rhs[a, 0]
                for k in range(dim):
                    dN[k, start + a] = rhs[a, 1 + k] / h  # d/dx = (1/h) d/ds


def build(centers, points, volume, indptr, indices, h, *, gamma=None, degree=3, power=3,
          extended_above=EXTENDED_ABOVE):
    """PHS RBF-FD interpolants ``r^power`` augmented with the monomials of ``degree``.

    ``volume`` and ``gamma`` are not used: PHS has no shape parameter and needs no volumes.
    """
    if power not in POWERS:
        raise ValueError(f"power {power!r}: one of {POWERS}")
    if degree < least_degree(power):
        raise ValueError(f"r^{power} needs a polynomial degree >= {least_degree(power)}")
    dim = centers.shape[1]
    nnz = indices.shape[0]
    N = np.empty(nnz)
    dN = np.empty((dim, nnz))
    condition = np.empty(centers.shape[0])
    counts = np.diff(indptr)
    max_n = int(counts.max()) if counts.size else 0
    _build(centers, points, indptr, indices, float(h), int(power), int(degree), max_n,
           float(extended_above), N, dN, condition)
    return N, dN, condition
