"""Discrete operators over CSR interpolants (Numba, parallel over centers).

Collocation operators (gradient, Laplacian) need the centers to be the points
themselves, so that ``f_i`` is known at the center; interpolation works to any points.

- gradient in difference form, Eq. 19 (also 59, 82): ``sum_j (f_j - f_i) grad N_ij``
- Brookshaw Laplacian, Eq. 22 (60, 83): ``sum_j B_ij (f_j - f_i)`` with
  ``B_ij = 2 r_ji . grad N_ij / |r_ji|^2``, ``r_ji = x_j - x_i``
- the corrected Brookshaw weights (:func:`corrected_brookshaw_weights`): the smallest
  change of ``B_ij`` that makes the operator exact for quadratics on the actual stencil.
  Eq. 22 is exact for quadratics only where the stencil is symmetric; on one-sided
  (wall) and irregular neighbourhoods it is not even consistent, and with near-flat RBF
  weights its error is tens of percent. On symmetric stencils the correction is zero.
- variable coefficient, DESIGN note 2 (the consistent form of Eqs. 37-38):
  ``sum_j (c_i + c_j) / 2 * B_ij (f_j - f_i)``, which is Eq. 22 for constant c = 1
- interpolation, Eq. 34: ``sum_j N_ij f_j``
- :class:`ParticleOperators`: the flat arrays of one discretization that the solvers step on

All kernels write into ``out`` so the time loops allocate nothing per step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numba import njit, prange

from sphpf.approx.linalg import lu_factor, lu_solve


# The weights below are built once per discretization and take milliseconds (the default
# job's 20,805 particles: 4 and 30 ms serial), so they run serial: parallel=True compiled
# them 3-4x slower (1-4 s of a fresh clone's first run) to save a few of those milliseconds.
@njit(cache=True)
def brookshaw_weights(centers, points, indptr, indices, dN, out):
    """``out[p] = 2 r_ji . grad N_ij / |r_ji|^2`` (zero for coincident points)."""
    n, dim = centers.shape
    for i in range(n):
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            dot = 0.0
            r2 = 0.0
            for k in range(dim):
                rk = points[j, k] - centers[i, k]
                dot += rk * dN[k, p]
                r2 += rk * rk
            out[p] = 2.0 * dot / r2 if r2 > 0.0 else 0.0


@njit(cache=True, inline="always")
def _scaled_monomials(point, center, scale, mono):
    """``mono = [q_k, q_k q_l (k <= l)]`` of ``q = (point - center) / scale``."""
    dim = point.shape[0]
    for k in range(dim):
        mono[k] = (point[k] - center[k]) / scale
    q = dim
    for k in range(dim):
        for l in range(k, dim):
            mono[q] = mono[k] * mono[l]
            q += 1


@njit(cache=True)
def corrected_brookshaw_weights(centers, points, indptr, indices, brookshaw, out):
    """Second-order consistent Laplacian weights from Brookshaw's (written into ``out``).

    With ``q = r_ji / s_i`` (``s_i`` the largest neighbour distance) and the monomials
    ``m(q) = [q_k, q_k q_l (k <= l)]``, the weights ``L = B + M lambda`` satisfy
    ``sum_j L_ij r_ji = 0`` and ``sum_j L_ij r_ji r_ji^T = 2 I`` (exactness for linear and
    quadratic fields) with the least change ``|L - B|`` (``(M^T M) lambda = t - M^T B``).
    A center whose stencil cannot carry the constraints (collinear or too few points)
    keeps Brookshaw's weights.
    """
    n, dim = centers.shape
    m = dim + dim * (dim + 1) // 2
    for i in range(n):
        start, stop = indptr[i], indptr[i + 1]
        scale = 0.0
        for p in range(start, stop):
            r2 = 0.0
            for k in range(dim):
                d = points[indices[p], k] - centers[i, k]
                r2 += d * d
            scale = max(scale, np.sqrt(r2))
        for p in range(start, stop):
            out[p] = brookshaw[p]
        if stop - start < m + 1 or scale == 0.0:
            continue
        # 2-D views as every dense solve takes (linalg: one compiled layout for all callers)
        normal = np.zeros((m, m))[:, :]
        rhs = np.zeros((m, 1))[:, :]
        mono = np.empty(m)
        # target: sum b q_k = 0, sum b q_k q_l = 2 delta_kl, in scaled weights b = L s^2
        q = 0
        for k in range(dim):
            for l in range(k, dim):
                rhs[dim + q, 0] = 2.0 if k == l else 0.0
                q += 1
        for p in range(start, stop):
            _scaled_monomials(points[indices[p]], centers[i], scale, mono)
            b = brookshaw[p] * scale * scale
            for a in range(m):
                rhs[a, 0] -= mono[a] * b
                for c in range(m):
                    normal[a, c] += mono[a] * mono[c]
        piv = np.empty(m, dtype=np.int64)
        if not lu_factor(normal, piv):
            continue
        # a nearly singular normal matrix means a degenerate stencil: keep Brookshaw
        smallest = np.inf
        for a in range(m):
            smallest = min(smallest, abs(normal[a, a]))
        if smallest < 1e-10:
            continue
        lu_solve(normal, piv, rhs)
        for p in range(start, stop):
            _scaled_monomials(points[indices[p]], centers[i], scale, mono)
            correction = 0.0
            for a in range(m):
                correction += mono[a] * rhs[a, 0]
            out[p] = brookshaw[p] + correction / (scale * scale)


LAPLACIANS = ("corrected", "brookshaw")


def laplacian_weights(centers, points, interp, kind: str = "corrected") -> np.ndarray:
    """Laplacian weights of an interpolant set: Brookshaw's Eq. 22 or its correction."""
    if kind not in LAPLACIANS:
        raise ValueError(f"laplacian kind {kind!r}: one of {LAPLACIANS}")
    weights = np.empty_like(interp.N)
    brookshaw_weights(centers, points, interp.indptr, interp.indices, interp.dN, weights)
    if kind == "brookshaw":
        return weights
    corrected = np.empty_like(weights)
    corrected_brookshaw_weights(centers, points, interp.indptr, interp.indices, weights,
                                corrected)
    return corrected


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
    # CSR straight from the pair arrays (sharing the weights): the same matrix a COO
    # (rows, indices) build gives, without its per-pair row array and copies (issue 10)
    off = sp.csr_matrix((brookshaw, indices, indptr), shape=(n, n_points))
    if not off.has_canonical_format:  # sorted as a COO build would, on a copy
        off = off.copy()
        off.sum_duplicates()
    diag = np.asarray(off.sum(axis=1)).ravel()
    return (off - sp.diags(diag, shape=(n, n_points))).tocsr()


def folded_laplacian(indptr, indices, weights, ghost_matrix, n_domain: int) -> sp.csr_matrix:
    """Laplacian weights over domain and ghost points as a matrix on domain values (L G)."""
    full = laplacian_matrix(indptr, indices, weights, n_domain + ghost_matrix.shape[0])
    # the ghost part first, then the domain columns compacted inside full's own arrays
    # instead of sliced into a copy: one matrix-sized temporary less at the spectrum
    # check's peak (issue 10); the same operands, the same sum
    ghost_part = full[:, n_domain:] @ ghost_matrix
    domain_indptr = np.empty(full.shape[0] + 1, dtype=np.int64)
    kept = _keep_columns_below(full.indptr, full.indices, full.data, n_domain, domain_indptr)
    domain_part = sp.csr_matrix((full.data[:kept], full.indices[:kept], domain_indptr),
                                shape=(full.shape[0], n_domain))
    del full
    return (domain_part + ghost_part).tocsr()


@njit(cache=True)
def _keep_columns_below(indptr, indices, data, limit, out_indptr):
    """Move each row's entries of column < ``limit`` to the front of ``indices`` and
    ``data``, in order (``M[:, :limit]`` in place); ``out_indptr`` its rows. Returns nnz."""
    kept = 0
    for i in range(indptr.shape[0] - 1):
        out_indptr[i] = kept
        for p in range(indptr[i], indptr[i + 1]):
            if indices[p] < limit:
                indices[kept] = indices[p]
                data[kept] = data[p]
                kept += 1
    out_indptr[indptr.shape[0] - 1] = kept
    return kept


def row_spread(matrix: sp.csr_matrix) -> np.ndarray:
    """``sum_{j != i} |M_ij| / |M_ii|`` per row: 1 for a positive (M-matrix) stencil."""
    diagonal = np.abs(matrix.diagonal())
    off = np.asarray(abs(matrix).sum(axis=1)).ravel() - diagonal
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(diagonal > 0, off / diagonal, np.inf)


@dataclass(frozen=True)
class ParticleOperators:
    """Flat arrays of one particle discretization.

    Rows ``indptr`` run over the ``n_domain`` domain particles; ``indices`` address all
    points (domain then ghosts). ``ghost_*`` is the CSR map G (n_ghost x n_domain) giving
    each ghost's value from domain values. ``dNdz``: the third derivative's weights of a
    3D discretization (None in 2D, whose solvers read ``dNdx``, ``dNdy`` only).
    """

    n_domain: int
    indptr: np.ndarray
    indices: np.ndarray
    dNdx: np.ndarray
    dNdy: np.ndarray
    laplacian: np.ndarray
    ghost_indptr: np.ndarray
    ghost_indices: np.ndarray
    ghost_weights: np.ndarray
    dNdz: np.ndarray | None = None

    @property
    def dim(self) -> int:
        return 2 if self.dNdz is None else 3

    def derivatives(self) -> tuple[np.ndarray, ...]:
        """The first-derivative weights, one array per axis (``dNdx, dNdy[, dNdz]``)."""
        return (self.dNdx, self.dNdy) if self.dNdz is None else \
            (self.dNdx, self.dNdy, self.dNdz)

    @property
    def n_points(self) -> int:
        return self.n_domain + self.ghost_indptr.shape[0] - 1

    def ghost_map(self) -> sp.csr_matrix:
        n_ghost = self.ghost_indptr.shape[0] - 1
        return sp.csr_matrix((self.ghost_weights, self.ghost_indices, self.ghost_indptr),
                             shape=(n_ghost, self.n_domain))

    def folded_laplacian(self) -> sp.csr_matrix:
        """The unit-coefficient Laplacian on domain values with ghosts folded in."""
        return folded_laplacian(self.indptr, self.indices, self.laplacian, self.ghost_map(),
                                self.n_domain)
