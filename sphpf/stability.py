"""Explicit time-step bounds from the actual operator (DESIGN note 8).

For ``df/dt = M f`` forward Euler multiplies each eigenmode by ``1 + dt lambda``; it is
stable when ``|1 + dt lambda| <= 1`` for every eigenvalue, i.e.
``dt <= -2 Re(lambda) / |lambda|^2``. An eigenvalue with a positive real part grows at
any dt: such an operator is reported before a run starts, not after it blows up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

DENSE_LIMIT = 4000  # up to this many unknowns the full spectrum is computed
RIGHTMOST_KRYLOV = 60  # Krylov basis size of the rightmost-eigenvalue search


@dataclass(frozen=True)
class StabilityReport:
    dt_max: float  # largest stable forward-Euler step (inf if no decaying mode)
    max_real: float  # largest real part of the spectrum (> 0: growing modes)
    spectral_radius: float
    growing: bool  # True when some mode grows at any dt
    gershgorin_dt: float  # 2 / max_i (sum_j w_ij + sum_j |w_ij|), a cheap reference
    method: str  # "dense" or "arpack"

    def describe(self) -> str:
        text = (f"forward-Euler bound dt <= {self.dt_max:.4g} ({self.method} spectrum, "
                f"spectral radius {self.spectral_radius:.4g})")
        if self.growing:
            text += f"; modes grow at any dt (max Re(lambda) = {self.max_real:.3g})"
        return text


def gershgorin_dt(matrix: sp.spmatrix) -> float:
    """``2 / max_i (sum_j w_ij + sum_j |w_ij|)`` over off-diagonal weights w."""
    m = sp.csr_matrix(matrix)
    off = m - sp.diags(m.diagonal())
    sums = np.asarray(off.sum(axis=1)).ravel()
    abs_sums = np.asarray(abs(off).sum(axis=1)).ravel()
    worst = float(np.max(sums + abs_sums)) if m.shape[0] else 0.0
    return 2.0 / worst if worst > 0 else np.inf


def forward_euler_report(matrix: sp.spmatrix, growth_tolerance: float = 1e-9) -> StabilityReport:
    """Stability of forward Euler for ``df/dt = matrix @ f``.

    Real parts below ``growth_tolerance * spectral_radius`` count as neutral (a conserved
    mode such as the constant under zero flux has lambda = 0 up to rounding).
    """
    n = matrix.shape[0]
    if n <= DENSE_LIMIT:
        eig = np.linalg.eigvals(matrix.toarray() if sp.issparse(matrix) else matrix)
        method = "dense"
    else:
        m = sp.csr_matrix(matrix)
        k = min(12, n - 2)
        largest = spla.eigs(m, k=k, which="LM", return_eigenvectors=False, tol=1e-8)
        # the rightmost eigenvalues of a Laplacian cluster near 0 relative to its spectral
        # radius: a wider Krylov basis than ARPACK's 2k + 1 converges 2-3x faster there
        # (82,538 particles: 65 s -> 23-29 s)
        rightmost = spla.eigs(m, k=k, which="LR", return_eigenvectors=False, tol=1e-8,
                              ncv=min(n - 1, max(2 * k + 1, RIGHTMOST_KRYLOV)),
                              maxiter=20 * n)
        eig = np.concatenate([largest, rightmost])
        method = "arpack"
    radius = float(np.max(np.abs(eig))) if eig.size else 0.0
    max_real = float(np.max(eig.real)) if eig.size else 0.0
    decaying = eig[eig.real < -growth_tolerance * radius]
    dt_max = float(np.min(-2.0 * decaying.real / np.abs(decaying) ** 2)) if decaying.size \
        else np.inf
    growing = max_real > growth_tolerance * radius
    return StabilityReport(dt_max, max_real, radius, growing,
                           gershgorin_dt(matrix), method)
