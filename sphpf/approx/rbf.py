"""Radial basis function interpolants with polynomial augmentation, paper Eqs. 39-57.

Per center ``x_c`` with support points ``x_1..x_n`` the local system (Eqs. 52-53) is

    G = [[R, P], [P^T, 0]],  R_ab = phi(|x_a - x_b|),  P_aq = p_q(x_a),

and the interpolants are ``N = {R(x_c) p(x_c)} G^-1`` (Eq. 56), their derivatives
``dN/dx_k = {dR(x_c)/dx_k dp(x_c)/dx_k} G^-1`` (Eq. 57). G is symmetric, so the weights
are the first n rows of ``G^-1 [R(x_c) p(x_c); dR/dx_k dp/dx_k]``.

Coordinates are shifted to the center and scaled by the support radius ``h`` before the
matrix is built (``s = (x - x_c) / h``): the basis is then ``exp(-gamma |s|^2)`` (Eq. 40)
or ``1 / sqrt(|s|^2 + gamma^2)`` (Eq. 41 divided by h, which leaves the interpolant
unchanged), and the polynomial block has entries of order one.

Near the flat limit (small gamma for the Gaussian, large for the IMQ) that is not enough
(DESIGN note 7): at gamma = 0.01, h = 2.5 spacings the entries are 1 - 0.01 r^2 + ... and
the condition number is ~1e18. Double LU then keeps polynomial reproduction but scrambles
the rest of the weights, enough to give Brookshaw's Laplacian an O(1) error on a quadratic.
Two measures, both exact in exact arithmetic: (1) the basis loses its constant and r^2
terms, which the polynomial augmentation annihilates anyway (``radial``), so the entries
keep their informative digits (condition ~1e14 at gamma = 0.01); (2) systems still above
``EXTENDED_ABOVE`` are solved in double-double arithmetic. The 1-norm condition estimate
of every center is returned so the caller can record or refuse it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sphpf.approx.chunks import over_chunks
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

GAUSSIAN = 0
INVERSE_MULTIQUADRIC = 1

# Double elimination loses about log10(condition) of its 16 digits; above this the local
# solve is carried in double-double so the weights keep ~8 correct digits or more.
EXTENDED_ABOVE = 1e8


@njit(cache=True)
def _exp_minus_one_minus_x(x):
    """e^x - 1 - x to full relative precision (series where the subtraction would cancel)."""
    if abs(x) > 0.5:
        return math.expm1(x) - x
    term = x * x / 2.0
    total = term
    k = 2
    while abs(term) > 1e-18 * abs(total):
        k += 1
        term *= x / k
        total += term
    return total


@njit(cache=True)
def _inv_sqrt_one_plus_u_minus_taylor(u):
    """(1 + u)^(-1/2) - 1 + u/2 to full relative precision."""
    if u > 0.25:
        return math.expm1(-0.5 * math.log1p(u)) + 0.5 * u
    coefficient = 0.375  # binomial(-1/2, 2)
    term = coefficient * u * u
    total = term
    k = 2
    while abs(term) > 1e-18 * abs(total):
        coefficient *= (-0.5 - k) / (k + 1)
        k += 1
        term = coefficient * u**k
        total += term
    return total


@njit(cache=True)
def radial(kind, gamma, r2, reduction):
    """Basis function and (1/r) d/dr of it, as functions of r^2 in scaled coordinates.

    ``reduction`` removes the flat part of the basis that the polynomial augmentation
    annihilates anyway: 1 subtracts phi(0) (any degree >= 0, since sum_b a_b = 0), 2 also
    the r^2 term (degree >= 1: sum_b a_b |s_a - s_b|^2 is then a constant that the
    polynomial absorbs). The interpolant is unchanged in exact arithmetic, but the matrix
    entries keep their informative digits: at gamma = 0.01 the plain Gaussian is
    1 - 0.01 r^2 + ..., and rounding 1 destroys what the weights depend on. The reduced
    basis is rescaled to entries of order one (a constant factor does not change N).
    """
    if kind == GAUSSIAN:  # Eq. 40: exp(-gamma r^2)
        x = -gamma * r2
        if reduction == 0:
            phi = math.exp(x)
            return phi, -2.0 * gamma * phi
        if reduction == 1:
            return math.expm1(x) / gamma, -2.0 * math.exp(x)
        return _exp_minus_one_minus_x(x) / (gamma * gamma), -2.0 * math.expm1(x) / gamma
    # Eq. 41 (times h): 1 / sqrt(r^2 + gamma^2)
    if reduction == 0:
        phi = 1.0 / math.sqrt(r2 + gamma * gamma)
        return phi, -phi * phi * phi
    u = r2 / (gamma * gamma)
    if reduction == 1:  # gamma * (phi - 1/gamma) = (1 + u)^(-1/2) - 1
        return math.expm1(-0.5 * math.log1p(u)) * gamma**2, -math.exp(-1.5 * math.log1p(u))
    # gamma^5 (phi - 1/gamma + r^2 / (2 gamma^3)), d/dr^2 of (1 + u)^(-1/2) + u/2 is
    # (1 - (1 + u)^(-3/2)) / (2 gamma^2)
    return (_inv_sqrt_one_plus_u_minus_taylor(u) * gamma**4,
            -math.expm1(-1.5 * math.log1p(u)) * gamma**2)


def reduction_for(kind: int, gamma: float, degree: int) -> int:
    """How much of the flat part to remove: the Gaussian always is near-flat on |s| <= 1
    for gamma <~ 1; the inverse multiquadric is near-flat for gamma >= 1."""
    if kind == INVERSE_MULTIQUADRIC and gamma < 1.0:
        return 0
    return 2 if degree >= 1 else 1


CHUNK = 256  # centers per thread's task: scratch arrays are allocated once per chunk


@njit(cache=True, nogil=True)  # nogil: over_chunks runs it on threads
def _build_rows(first, last, centers, points, indptr, indices, h, kind, gamma, degree,
                reduction, max_n, extended_above, N, dN, condition):
    """The weights of centers ``first..last-1`` (``build``), with scratch arrays of their own."""
    dim = centers.shape[1]
    m = poly_size(dim, degree)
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
    for i in range(first, last):
        start = indptr[i]
        n = indptr[i + 1] - start
        size = n + m
        g = g_full[:size, :size]
        rhs = rhs_full[:size, :]  # a 2-D view as every dense solve takes (linalg)
        piv = piv_full[:size]
        work = work_full[:size]
        g[:, :] = 0.0
        rhs[:, :] = 0.0
        for a in range(n):
            j = indices[start + a]
            for k in range(dim):
                s[a, k] = (points[j, k] - centers[i, k]) / h
        for a in range(n):
            for b in range(a, n):
                r2 = 0.0
                for k in range(dim):
                    d = s[a, k] - s[b, k]
                    r2 += d * d
                phi, _ = radial(kind, gamma, r2, reduction)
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
            phi, dphi_r = radial(kind, gamma, r2, reduction)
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
        # element by element: an array assignment's shape check compiles Numba's
        # string formatting for its error message (2 s of a fresh clone's first run)
        for a in range(size):
            for b in range(size):
                g_copy[a, b] = g[a, b]
        if not lu_factor(g, piv):
            condition[i] = np.inf
            for a in range(n):
                N[start + a] = np.nan
                for k in range(dim):
                    dN[k, start + a] = np.nan
            continue
        condition[i] = g_norm * inverse_norm1_estimate(g, piv, work)
        if condition[i] > extended_above:
            # Too ill-conditioned for double elimination: redo it in double-double.
            g_lo = g_lo_full[:size * size].reshape((size, size))
            rhs_lo = rhs_lo_full[:size, :]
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


def build(centers, points, volume, indptr, indices, h, *, kind, gamma, degree=1, power=None,
          extended_above=EXTENDED_ABOVE):
    """RBF interpolants (Eqs. 56-57) with polynomial augmentation of ``degree`` 0, 1 or 2.

    Local systems with a condition estimate above ``extended_above`` are solved in
    double-double arithmetic. ``volume`` and ``power`` (rbf_phs) are not used: RBF
    interpolants need no volumes.
    """
    dim = centers.shape[1]
    nnz = indices.shape[0]
    N = np.empty(nnz)
    dN = np.empty((dim, nnz))
    condition = np.empty(centers.shape[0])
    counts = np.diff(indptr)
    max_n = int(counts.max()) if counts.size else 0
    args = (centers, points, indptr, indices, float(h), kind, float(gamma), int(degree),
            reduction_for(kind, gamma, degree), max_n, float(extended_above), N, dN, condition)
    over_chunks(_build_rows, centers.shape[0], CHUNK, *args)
    return N, dN, condition
