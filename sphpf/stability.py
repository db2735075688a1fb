"""Explicit time-step bounds from the actual operator (DESIGN note 8).

For ``df/dt = M f`` forward Euler multiplies each eigenmode by ``1 + dt lambda``; it is
stable when ``|1 + dt lambda| <= 1`` for every eigenvalue, i.e.
``dt <= -2 Re(lambda) / |lambda|^2``. An eigenvalue with a positive real part grows at
any dt: such an operator is reported before a run starts, not after it blows up.

Large operators (above ``DENSE_LIMIT`` unknowns) are checked with ARPACK in three parts,
each sized by what it must deliver rather than by full convergence (timings:
``benchmarks/results/stability_check.md``):

1. dt_max from the largest-magnitude eigenvalues (for a Laplacian nearly real and negative):
   ``LARGEST_K`` Ritz values at ``tol = 1e-2`` lie within ~0.05 % of the converged ones. On
   a lattice the top of the spectrum is a dense, degenerate cluster that ARPACK converges to
   1e-8 only in minutes; these Ritz values approach it from inside, so dt_max errs high by
   that much (the callers keep a 0.9 safety factor).
2. A screen for growing modes: the ``RIGHTMOST_K`` rightmost eigenvalues of ``M + rho I``
   (rho the spectral radius) at ``tol`` = the resolution (below). The shift changes only
   ARPACK's stopping test, ``residual <= tol |theta|``: for ``M`` itself the rightmost theta
   are ~0 (the constant and smooth modes, ~1e-5 rho apart), and converging each of them
   relative to their own size was the slow part of the old check. After the shift the test
   asks for an absolute ``resolution * rho``, which resolves that cluster as a whole.
   The screen runs in single precision (``_screen_matrix``): its ~1,200 products (at
   ``RESOLUTION``) and ARPACK's orthogonalization against the basis are memory-bound, and
   at half the bytes the whole check takes 0.56x the time (82,538 unknowns: 3.6 s against
   6.4 s). Rounding to float32 moves eigenvalues near 0 by ~1e-6 rho (the constant mode's
   0 was seen at up to +3e-6 rho), so screen values up to ``SCREEN_FLOOR * rho`` (a tenth
   of the finest resolution) are neutral; above it they are refined in double precision
   (part 3).
3. Only when the screen sees a real part above ``SCREEN_FLOOR * rho``, those are converged to
   ``REFINE_TOL`` on ``M`` from the screen's vector: fast, since a growing mode is an
   outlier. Ritz values of a non-normal M can overshoot, so this also rules on the screen.

Rejected: shift-invert or Cayley ARPACK (SuperLU of ``M - sigma I`` alone takes 3-5 s at
82k unknowns, then ~50 ms a solve); forward-Euler steps on random data (a mode growing at
``a`` needs ~ln(sqrt(n)) rho / a steps to stand out of the noise: thousands of products for
the rates met in practice, where a Krylov search over the same products needs a few hundred);
a larger Krylov basis for the screen (40 or 80 vectors: the same ~1,000 products and more
orthogonalizing, 7.4 and 11.7 s against 6.0 s at 82,538 unknowns); a 2-thread Numba product
(1.4-1.7 ms against scipy's one-thread 1.2 ms in float32).

Resolution: a mode with ``Re(lambda) < ~resolution * rho`` may go unseen (a smooth one at
1.3e-4 rho behind decaying ones, as planted in the tests, was found in 20 of 20 draws).
Without a horizon the screen resolves ``RESOLUTION * rho``: at dt <= dt_max ~ 2 / rho such
a mode gains at most ``exp(2 RESOLUTION N)`` over N steps (e over 5,000). With ``horizon``
H, the time over which the run applies the operator (its largest multiplier of M times
t_end, :func:`sphpf.solvers.sph_pfm.growth_horizon`), it resolves ``1 / H``: a mode it can
miss grows at most e-fold in the run. That is coarser than ``RESOLUTION * rho`` for short
runs (SPH's smaller rho, coarse particles), where the screen's products, ~ 1 / sqrt of the
resolution, weigh most against the loop; it is held within ``RESOLUTION`` and
``COARSEST_RESOLUTION`` (times rho). So a run with ``H rho > 1e4`` keeps ``RESOLUTION``,
and a mode below it may grow by ``exp(RESOLUTION rho H)`` there.
The growing modes met in practice (near-flat RBF rows, uniform random particles) have
``Re(lambda) / rho`` of 6e-3 to 5e-2 (found and converged in < 1 s at 20-30k unknowns),
above ``COARSEST_RESOLUTION``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numba import njit
from threadpoolctl import ThreadpoolController

#: the way out named wherever an operator with growing modes is refused: uniform random
#: points are the usual cause (near-coincident pairs), relaxing them the cure
RANDOM_WAY_OUT = ("uniform random particles: particles=relaxed, which spreads them by "
                  "particles.relax=10 iterations")
DENSE_LIMIT = 4000  # up to this many unknowns the full spectrum is computed
RADIUS_DENSE_LIMIT = 200  # spectral_radius's: above, ARPACK's largest Ritz values
LARGEST_K, LARGEST_TOL = 4, 1e-2  # Ritz values for dt_max (module docstring, part 1)
RESOLUTION = 1e-4  # growth-screen accuracy relative to the spectral radius (part 2), finest
COARSEST_RESOLUTION = 1e-3  # the coarsest a run's horizon sets (docstring, Resolution)
REFINE_TOL = 1e-8  # a growing mode's real part is converged to this (part 3)
RIGHTMOST_K = 4  # rightmost eigenvalues the screen converges (3 let a mode hide, see tests)
SCREEN_DTYPE = np.float32  # the screen's matrix and Krylov basis (part 2)
SCREEN_FLOOR = 1e-5  # screen values below this times rho are float32 rounding: neutral
KRYLOV = 20  # Krylov basis size of each search (larger: fewer products, more orthogonalizing)
#: a warm-started radius (:func:`dominant_ritz` from a start vector): its Ritz values and
#: basis, and its matrix's precision (float32 rounding moves the radius by ~4e-7 of it, well
#: within LARGEST_TOL's ~1e-4; the products and the basis at half the bytes: 0.8-0.9x the
#: time on issue 28's bands)
WARM_K, WARM_KRYLOV, WARM_DTYPE = 2, 16, np.float32
_BLAS: list = []  # the process's threadpoolctl controller, made at the first call


def _one_blas_thread():
    """``threadpool_limits(limits=1, user_api="blas")`` from one controller made once: a
    controller scans the process's libraries (~5 ms, a sixth of a rebuilt Gauss band's
    bound when each call made its own); the BLAS libraries are loaded by then (numpy's and
    scipy's, imported above)."""
    if not _BLAS:
        _BLAS.append(ThreadpoolController())
    return _BLAS[0].limit(limits=1, user_api="blas")


@dataclass(frozen=True)
class StabilityReport:
    dt_max: float  # largest stable forward-Euler step (inf if no decaying mode)
    max_real: float  # largest real part of the spectrum (> 0: growing modes)
    spectral_radius: float
    growing: bool  # True when some mode grows at any dt
    gershgorin_dt: float  # 2 / max_i (sum_j w_ij + sum_j |w_ij|), a cheap reference
    method: str  # "dense", "arpack" or "symbol" (a lattice stencil's Fourier symbol)
    resolution: float = 0.0  # growth rates below this may go unseen (0: full spectrum)

    def describe(self) -> str:
        text = (f"forward-Euler bound dt <= {self.dt_max:.4g} ({self.method} spectrum, "
                f"spectral radius {self.spectral_radius:.4g}")
        text += f", growth screened to {self.resolution:.3g})" if self.resolution else ")"
        if self.growing:
            text += f"; modes grow at any dt (max Re(lambda) = {self.max_real:.3g})"
        return text

    def resolves(self, horizon: float | None) -> bool:
        """Whether this report's screen is as fine as one for ``horizon`` would be (a full
        spectrum always is): a stored report answers a later run with it."""
        if self.resolution == 0.0:
            return True
        needed = screen_resolution(self.spectral_radius, horizon) * self.spectral_radius
        return self.resolution <= needed * (1.0 + 1e-12)


def screen_resolution(radius: float, horizon: float | None) -> float:
    """The growth screen's resolution relative to the spectral radius ``radius``:
    ``1 / (horizon radius)`` within ``[RESOLUTION, COARSEST_RESOLUTION]``, ``RESOLUTION``
    without a horizon (module docstring, Resolution)."""
    if horizon is None or not horizon > 0.0 or not radius > 0.0:
        return RESOLUTION
    return min(COARSEST_RESOLUTION, max(RESOLUTION, 1.0 / (horizon * radius)))


GERSHGORIN_ROWS = 8192  # rows per block of the Gershgorin sums (scratch per block)


@njit(cache=True)
def _row_layout(indptr, indices, n_cols, positions):
    """``positions[i]``: where row i stores its diagonal entry (-1: it does not). Returns
    whether no row stores a column twice."""
    seen = np.full(n_cols, -1, dtype=np.int64)
    unique = True
    for i in range(positions.shape[0]):
        positions[i] = -1
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if seen[j] == i:
                unique = False
            seen[j] = i
            if j == i:
                positions[i] = p
    return unique


# How scipy (1.17) orders a row of ``m + D`` for a diagonal D whose columns m already stores:
# in m's order when m is canonical (a merge of sorted rows), reversed when it is not (the
# general path's linked list, csr_binop_csr_general). The sums below follow the same order,
# so that they are scipy's bit for bit (tests/test_stability_memory.py holds this).


def _layout(m: sp.csr_matrix):
    positions = np.empty(m.shape[0], dtype=np.int64)
    unique = _row_layout(m.indptr, m.indices, m.shape[1], positions)
    return positions, unique, not m.has_canonical_format


def gershgorin_dt(matrix: sp.spmatrix) -> float:
    """``2 / max_i (sum_j w_ij + sum_j |w_ij|)`` over off-diagonal weights w.

    The row sums are those of scipy's ``m - diag(m)`` (its zero entries dropped, its rows
    in scipy's order), each by ``np.add.reduceat`` as scipy's ``sum(axis=1)`` takes it, but
    over blocks of rows: no copy of the whole matrix or of its absolute values (issue 10).
    """
    m = sp.csr_matrix(matrix)
    n = m.shape[0]
    _, unique, reverse = _layout(m)
    if not unique:  # duplicates: scipy's own sums, as before
        off = m - sp.diags(m.diagonal())
        sums = np.asarray(off.sum(axis=1)).ravel()
        abs_sums = np.asarray(abs(off).sum(axis=1)).ravel()
        worst = float(np.max(sums + abs_sums)) if n else 0.0
        return 2.0 / worst if worst > 0 else np.inf
    block_worst = []
    for start in range(0, n, GERSHGORIN_ROWS):
        stop = min(n, start + GERSHGORIN_ROWS)
        lo, hi = m.indptr[start], m.indptr[stop]
        counts = np.diff(m.indptr[start:stop + 1])
        rows = np.repeat(np.arange(start, stop), counts)
        order = np.arange(lo, hi)
        if reverse:  # entry p of a row [b, e) at b + e - 1 - p
            order = np.repeat(m.indptr[start:stop] + m.indptr[start + 1:stop + 1] - 1,
                              counts) - order
        values = m.data[order]
        diagonal = m.indices[order] == rows
        values[diagonal] -= values[diagonal]  # m_ii - m_ii, as m - diag(m) has it
        keep = values != 0
        values, rows = values[keep], rows[keep]
        starts = np.searchsorted(rows, np.arange(start, stop))
        nonempty = np.flatnonzero(np.diff(np.r_[starts, len(rows)]))
        sums = np.zeros(stop - start)
        abs_sums = np.zeros(stop - start)
        if len(values):
            sums[nonempty] = np.add.reduceat(values, starts[nonempty])
            abs_sums[nonempty] = np.add.reduceat(np.abs(values), starts[nonempty])
        block_worst.append(np.max(sums + abs_sums))
    worst = float(np.max(block_worst)) if n else 0.0  # np.max: a NaN propagates
    return 2.0 / worst if worst > 0 else np.inf


def _arpack(op, which: str, tol: float, v0: np.ndarray, k: int = 1, vectors: bool = False,
            ncv: int = KRYLOV):
    """``eigs`` with a fixed start vector (deterministic); the converged part if it stops."""
    n = op.shape[0]
    try:
        return spla.eigs(op, k=k, which=which, tol=tol, v0=v0, ncv=min(n - 1, ncv),
                         maxiter=20 * n, return_eigenvectors=vectors)
    except spla.ArpackNoConvergence as err:
        return (err.eigenvalues, err.eigenvectors) if vectors else err.eigenvalues


def _screen_matrix(m: sp.csr_matrix, shift: float) -> sp.csr_matrix:
    """``m + shift I`` in ``SCREEN_DTYPE``: a copy of m's values at half their bytes, m's
    index arrays shared where every row stores its diagonal once (the folded Laplacian)."""
    data = m.data.astype(SCREEN_DTYPE)
    positions, unique, _ = _layout(m)
    shift = SCREEN_DTYPE(shift)
    if unique and (positions >= 0).all():
        data[positions] += shift
        return sp.csr_matrix((data, m.indices, m.indptr), shape=m.shape, copy=False)
    screen = sp.csr_matrix((data, m.indices, m.indptr), shape=m.shape)
    return (screen + shift * sp.identity(m.shape[0], dtype=SCREEN_DTYPE, format="csr")).tocsr()


def _sparse_spectrum(m: sp.csr_matrix, growth_tolerance: float, horizon: float | None):
    """Eigenvalues that decide the report (module docstring, parts 1-3), the radius and the
    screen's relative resolution."""
    n = m.shape[0]
    v0 = np.random.default_rng(0).standard_normal(n)
    largest = _arpack(m, "LM", LARGEST_TOL, v0, k=LARGEST_K)
    radius = float(np.max(np.abs(largest)))
    shift = float(SCREEN_DTYPE(radius))  # rho as the screen's matrix holds it
    resolution = screen_resolution(radius, horizon)
    theta, vector = _arpack(_screen_matrix(m, shift), "LR", resolution,
                            v0.astype(SCREEN_DTYPE), k=RIGHTMOST_K, vectors=True)
    rightmost = theta.astype(complex) - shift
    threshold = growth_tolerance * radius
    growing = int(np.sum(rightmost.real > max(threshold, SCREEN_FLOOR * radius)))
    if growing:
        # converge only the growing ones: converging modes near 0 to REFINE_TOL is the slow
        # part. If that loses the growth (a screen value overshot, or ARPACK settled on
        # another eigenvalue), converge one more to decide: the slow search, rarely needed.
        start = vector[:, np.argmax(rightmost.real)].astype(complex)
        start = start.real + start.imag
        refined = _arpack(m, "LR", REFINE_TOL, start, k=growing)
        if not refined.size or refined.real.max() <= threshold:
            refined = _arpack(m, "LR", REFINE_TOL, start, k=growing + 1)
        rightmost = refined if refined.size else rightmost
    else:  # within the floor a screen value's sign is float32 rounding (docstring, part 2)
        rightmost = np.minimum(rightmost.real, 0.0) + 1j * rightmost.imag
    # a zero-flux Laplacian holds the constants exactly: its lambda (~0) is the right end of
    # a stable spectrum, which the screen only sees to within RESOLUTION * radius
    ones = np.ones(n)
    image = m @ ones
    if np.linalg.norm(image) <= growth_tolerance * radius * np.sqrt(n):
        rightmost = np.append(rightmost, image.mean())
    return np.concatenate([largest, rightmost]), radius, resolution


def spectral_radius(matrix: sp.spmatrix) -> float:
    """The largest ``|lambda|`` of ``matrix``: its full spectrum up to ``RADIUS_DENSE_LIMIT``
    unknowns, else the largest-magnitude Ritz values of part 1 of the module docstring
    (within ~0.05 % of the converged ones, from inside: callers keep a safety factor), as
    :func:`forward_euler_report` takes them, without the growth screen (~30 ms at 30,000
    unknowns, where a dense spectrum of 3,000 takes seconds)."""
    return dominant_ritz(matrix)[0]


def dominant_ritz(matrix: sp.spmatrix, start: np.ndarray | None = None
                  ) -> tuple[float, np.ndarray | None]:
    """:func:`spectral_radius` and the Ritz vector of its largest ``|lambda|`` (real and
    imaginary parts summed: a real vector in a complex pair's plane; None from a dense
    spectrum). ``start=None``: the radius is :func:`spectral_radius`'s, bit for bit (the same
    Ritz values from the same random vector). With ``start`` (a previous operator's vector
    mapped onto this one's unknowns, with a random part where it is new: the Gauss band's
    rebuilds, :mod:`sphpf.steppers.gauss_band`) ARPACK starts from it and converges
    ``WARM_K`` Ritz values in a basis of ``WARM_KRYLOV`` at ``LARGEST_TOL``, in
    ``WARM_DTYPE``: ~40 products against ~56, and from the band before's top mode the
    radius lies closer to the converged one (issue 28: 1e-4 below it against 6e-4 from
    the random vector)."""
    n = matrix.shape[0]
    if n <= RADIUS_DENSE_LIMIT:
        dense = matrix.toarray() if sp.issparse(matrix) else np.asarray(matrix)
        return (float(np.abs(np.linalg.eigvals(dense)).max()) if n else 0.0), None
    m = sp.csr_matrix(matrix, dtype=float)
    with _one_blas_thread():
        if start is None:
            v0, k, ncv = np.random.default_rng(0).standard_normal(n), LARGEST_K, KRYLOV
        else:
            m = m.astype(WARM_DTYPE)
            v0, k, ncv = np.asarray(start, dtype=WARM_DTYPE), WARM_K, WARM_KRYLOV
        values, vectors = _arpack(m, "LM", LARGEST_TOL, v0, k=k, vectors=True, ncv=ncv)
    if not values.size:
        raise ValueError("ARPACK converged no Ritz value of the operator")
    top = int(np.argmax(np.abs(values)))
    vector = vectors[:, top].real + vectors[:, top].imag
    return float(np.abs(values[top])), vector.astype(float)


#: :class:`CarriedRadius`'s random part on the unknowns new to an operator, this many times
#: the carried vector's norm (a mode the new unknowns bring gets a start of its own: without
#: it the Gauss band's measurement missed one by 0.8 %, issue 28)
FRESH_WEIGHT = 3.0


class CarriedRadius:
    """Spectral radii of a sequence of operators on changing sets of unknowns (the Gauss
    band's rebuilt bands), each measured by :func:`dominant_ritz` from the last one's
    dominant Ritz vector (:meth:`start`); the first from ARPACK's random start. ``ids``: the
    sorted unknowns of the last measured operator, ``vector`` its Ritz vector (empty: none
    yet); ``fresh_weight``: the random part's norm on new unknowns over the vector's."""

    def __init__(self, ids=None, vector=None, fresh_weight: float = FRESH_WEIGHT):
        self.fresh_weight = fresh_weight
        self.ids = np.zeros(0, np.int64) if ids is None else np.asarray(ids, np.int64)
        self.vector = np.zeros(0) if vector is None else np.asarray(vector, float)

    def measure(self, matrix: sp.spmatrix, active: np.ndarray) -> float:
        """The radius of ``matrix`` on the sorted unknowns ``active``; its Ritz vector kept
        for the next measurement."""
        radius, vector = dominant_ritz(matrix, self.start(active))
        self.ids, self.vector = active, (np.zeros(0) if vector is None else vector)
        return radius

    def start(self, active: np.ndarray) -> np.ndarray | None:
        """The last Ritz vector on the unknowns of ``active`` still there (zero where one is
        new), plus a random part on the new ones (on all of them if none is new)
        ``fresh_weight`` times its norm, so that a mode that lives on the new unknowns is
        not missed; None (the random start) without a vector or when none of its unknowns
        is left."""
        if not len(self.vector):
            return None
        kept = np.isin(self.ids, active, assume_unique=True)
        start = np.zeros(len(active))
        start[np.searchsorted(active, self.ids[kept])] = self.vector[kept]
        norm = float(np.linalg.norm(start))
        if norm == 0.0:
            return None
        fresh = ~np.isin(active, self.ids, assume_unique=True)
        noise = np.random.default_rng(0).standard_normal(len(active))
        if fresh.any():
            noise[~fresh] = 0.0
        return start + self.fresh_weight * norm / np.linalg.norm(noise) * noise


def forward_euler_report(matrix: sp.spmatrix, growth_tolerance: float = 1e-9,
                         horizon: float | None = None) -> StabilityReport:
    """Stability of forward Euler for ``df/dt = matrix @ f``.

    Parameters
    ----------
    matrix : sparse or dense (n, n) array
        The operator ``M``. Up to ``DENSE_LIMIT`` unknowns its full spectrum is computed;
        above, the extreme eigenvalues by ARPACK (module docstring).
    growth_tolerance : float
        Real parts below ``growth_tolerance * spectral_radius`` count as neutral (a conserved
        mode such as the constant under zero flux has lambda = 0 up to rounding).
    horizon : float, optional
        The time over which the run applies ``M`` (its largest multiplier of M times
        t_end): the growth screen then resolves ``1 / horizon`` (module docstring,
        Resolution). None: ``RESOLUTION`` times the spectral radius.

    Returns
    -------
    StabilityReport
        ``dt_max = min -2 Re(lambda) / |lambda|^2`` over the decaying eigenvalues found,
        the largest real part, the spectral radius and whether a mode grows.
    """
    n = matrix.shape[0]
    if n <= DENSE_LIMIT:
        eig = np.linalg.eigvals(matrix.toarray() if sp.issparse(matrix) else matrix)
        method, resolution = "dense", 0.0
    else:
        # one BLAS thread: ARPACK's dense work is memory-bound gemv on (n, ncv) blocks, and
        # OpenBLAS threads that spin on a busy core (a parallel sweep, a loaded machine) made
        # the check 6-7x slower (37,159 unknowns at load 6: 33-40 s against 5.4 s)
        with _one_blas_thread():
            eig, radius, relative = _sparse_spectrum(sp.csr_matrix(matrix, dtype=float),
                                                     growth_tolerance, horizon)
        method, resolution = "arpack", relative * radius
    return spectrum_report(eig, gershgorin_dt(matrix), method, resolution, growth_tolerance)


def spectrum_report(eig: np.ndarray, gershgorin: float, method: str, resolution: float = 0.0,
                    growth_tolerance: float = 1e-9) -> StabilityReport:
    """The report of :func:`forward_euler_report` from eigenvalues ``eig`` (all of them, or
    the extreme ones found, as ``method`` says) and the Gershgorin bound ``gershgorin``."""
    radius = float(np.max(np.abs(eig))) if eig.size else 0.0
    max_real = float(np.max(eig.real)) if eig.size else 0.0
    decaying = eig[eig.real < -growth_tolerance * radius]
    dt_max = float(np.min(-2.0 * decaying.real / np.abs(decaying) ** 2)) if decaying.size \
        else np.inf
    growing = max_real > growth_tolerance * radius
    return StabilityReport(dt_max, max_real, radius, growing, gershgorin, method, resolution)
