"""Normalized (Shepard-corrected) SPH kernel interpolants, paper Eqs. 10-18.

``N_ij = W_ij V_j / D_i`` and ``grad N_ij = grad W_ij V_j / D_i`` with
``D_i = sum_j W_ij V_j`` (Eqs. 15-16, 18): zero-order consistent only. The support radius
``h`` handed in is the radius of the neighbourhood; the kernels' own smoothing length is
``h / support_factor`` (2 for the cubic spline and Wendland, whose support is 2 smoothing
lengths; 3 for the Gaussian, truncated at 3 smoothing lengths where it is below 1.3e-4).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

GAUSS = 0
CUBIC = 1
WENDLAND = 2

SUPPORT_FACTOR = {GAUSS: 3.0, CUBIC: 2.0, WENDLAND: 2.0}


def normalization(kernel: int, dim: int) -> float:
    """Constant C with ``W = C / h^d * w(R)``, so that W integrates to 1 (Eq. 7).

    The printed constants of Eqs. 11-12 are wrong for the printed polynomials
    (DESIGN note 4b); these are the ones for ``(2-R)^3 - 4(1-R)^3`` and ``(2-R)^4 (2R+1)``.
    """
    if kernel == GAUSS:  # Eq. 10
        return 1.0 / math.pi ** (dim / 2.0)
    if kernel == CUBIC:  # Eq. 11
        return {1: 1.0 / 6.0, 2: 5.0 / (14.0 * math.pi), 3: 1.0 / (4.0 * math.pi)}[dim]
    if kernel == WENDLAND:  # Eq. 12
        return {1: 3.0 / 64.0, 2: 7.0 / (64.0 * math.pi), 3: 21.0 / (256.0 * math.pi)}[dim]
    raise ValueError(f"unknown SPH kernel id {kernel}")


@njit(cache=True)
def kernel_shape(kernel, q):
    """Unnormalized kernel w(R) and dw/dR at R = ``q`` (Eqs. 10-12)."""
    if kernel == GAUSS:
        if q >= 3.0:
            return 0.0, 0.0
        w = math.exp(-q * q)
        return w, -2.0 * q * w
    if kernel == CUBIC:
        if q >= 2.0:
            return 0.0, 0.0
        a = 2.0 - q
        if q < 1.0:
            b = 1.0 - q
            return a * a * a - 4.0 * b * b * b, -3.0 * a * a + 12.0 * b * b
        return a * a * a, -3.0 * a * a
    # Wendland quintic
    if q >= 2.0:
        return 0.0, 0.0
    a = 2.0 - q
    a3 = a * a * a
    return a3 * a * (2.0 * q + 1.0), -4.0 * a3 * (2.0 * q + 1.0) + 2.0 * a3 * a


@njit(cache=True, parallel=True)
def _build(centers, points, volume, indptr, indices, smoothing, kernel, norm, N, dN):
    n_centers, dim = centers.shape
    scale = norm / smoothing**dim
    for i in prange(n_centers):
        total = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            r2 = 0.0
            for k in range(dim):
                dx = centers[i, k] - points[j, k]
                r2 += dx * dx
            r = math.sqrt(r2)
            w, dw = kernel_shape(kernel, r / smoothing)
            wv = scale * w * volume[j]
            N[p] = wv
            total += wv
            # grad_i W(x_i - x_j) = W'(R) / h * (x_i - x_j) / r; zero at r = 0 by symmetry.
            factor = scale * dw / smoothing / r * volume[j] if r > 0.0 else 0.0
            for k in range(dim):
                dN[k, p] = factor * (centers[i, k] - points[j, k])
        if total > 0.0:
            inv = 1.0 / total
            for p in range(indptr[i], indptr[i + 1]):
                N[p] *= inv
                for k in range(dim):
                    dN[k, p] *= inv


def build(centers, points, volume, indptr, indices, h, *, kernel, gamma=None, degree=None,
          power=None):
    """Normalized SPH interpolants (Eqs. 15-16). ``gamma``, ``degree`` and ``power`` do not
    apply."""
    dim = centers.shape[1]
    nnz = indices.shape[0]
    N = np.empty(nnz)
    dN = np.empty((dim, nnz))
    smoothing = h / SUPPORT_FACTOR[kernel]
    _build(centers, points, volume, indptr, indices, smoothing, kernel,
           normalization(kernel, dim), N, dN)
    ones = np.ones(centers.shape[0])
    return N, dN, ones
