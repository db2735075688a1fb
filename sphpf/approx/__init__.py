"""Meshfree interpolant families, one module each, registered by name in ``FAMILIES``.

Every family is a builder with one signature::

    build(centers, points, volume, indptr, indices, h, *, gamma, degree, power)
        -> (N, dN, condition)

over CSR neighbourhoods (``neighbors.radius_neighbors``) with support radius ``h``;
:func:`build_interpolants` wraps it into an :class:`Interpolants` and checks it.
Adding a family is one module plus one line in ``FAMILIES``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np
from numba import njit

from sphpf import NumericalError
from sphpf.approx import mls, phs, rbf, sph
from sphpf.neighbors import radius_neighbors


@dataclass(frozen=True)
class Family:
    """A registered interpolant family.

    Attributes
    ----------
    build : callable
        The builder (see module docstring).
    default_h : float
        Default support radius in particle spacings.
    default_degree : int
        Polynomial degree of the basis (RBF augmentation, MLS basis); 0 for SPH.
    degrees : tuple of int
        The degrees ``kernel.degree`` may take.
    uses_gamma : bool
        Whether the shape parameter ``gamma`` enters.
    label : str
        Name as in the paper's figures.
    sharper : float
        Factor on ``gamma`` that moves the basis away from its flat limit (Gaussian: larger
        gamma; IMQ: smaller); 1 for families without a shape parameter.
    points_per_term : int
        Stencil points the family needs per polynomial term (``config.check_support``): 1
        (a square local system); 2 for PHS RBF-FD, the practice of Flyer et al. (2016).
    """

    build: Callable
    default_h: float
    default_degree: int
    degrees: tuple[int, ...]
    uses_gamma: bool
    label: str
    sharper: float = 1.0
    points_per_term: int = 1


FAMILIES: dict[str, Family] = {
    "sph_gauss": Family(partial(sph.build, kernel=sph.GAUSS), 3.0, 0, (0,), False, "SPH-GE"),
    "sph_cubic": Family(partial(sph.build, kernel=sph.CUBIC), 2.5, 0, (0,), False, "SPH-S3"),
    "sph_wendland": Family(partial(sph.build, kernel=sph.WENDLAND), 2.5, 0, (0,), False,
                           "SPH-W"),
    "rbf_ge": Family(partial(rbf.build, kind=rbf.GAUSSIAN), 2.5, 1, (0, 1, 2), True, "RBF-GE",
                     10.0),
    "rbf_imq": Family(partial(rbf.build, kind=rbf.INVERSE_MULTIQUADRIC), 2.5, 1, (0, 1, 2),
                      True, "RBF-IMQ", 0.1),
    "mls_s3": Family(partial(mls.build, kind=mls.CUBIC_SPLINE), 2.5, 2, (1, 2), False, "MLS-S3"),
    "mls_s4": Family(partial(mls.build, kind=mls.QUARTIC_SPLINE), 2.5, 2, (1, 2), False,
                     "MLS-S4"),
    "rbf_phs": Family(phs.build, 3.0, 3, phs.DEGREES, False, "RBF-PHS", points_per_term=2),
}


@dataclass(frozen=True)
class Interpolants:
    """Interpolants of one family at a set of centers, in CSR layout.

    ``N[p]`` and ``dN[:, p]`` belong to the pair (center ``i``, point ``indices[p]``) for
    ``indptr[i] <= p < indptr[i+1]``: ``f(x_i) ~ sum_p N[p] f[indices[p]]`` (Eq. 4) and
    ``grad f(x_i) ~ sum_p dN[:, p] (f[indices[p]] - f_i)`` (Eq. 19).
    """

    family: str
    h: float
    indptr: np.ndarray
    indices: np.ndarray
    N: np.ndarray
    dN: np.ndarray
    condition: np.ndarray  # 1-norm condition estimate of each local system (1 for SPH)
    reproduction_error: np.ndarray  # per center, see polynomial_reproduction_error

    @property
    def dNdx(self) -> np.ndarray:
        return self.dN[0]

    @property
    def dNdy(self) -> np.ndarray:
        return self.dN[1]

    @property
    def n_centers(self) -> int:
        return self.indptr.shape[0] - 1


# serial: a check over the pairs, milliseconds per discretization; parallel=True compiled
# it 3x slower (1-2 s of a fresh clone's first run), as operators.brookshaw_weights
@njit(cache=True)
def polynomial_reproduction_error(centers, points, indptr, indices, N, dN, h, degree, out):
    """Largest error of the weights in reproducing the monomials of total degree <= ``degree``.

    In local coordinates ``s = (x - x_c)/h``: ``sum N_a p(s_a) = p(0)`` and
    ``h sum dN_a p(s_a) = dp/ds(0)`` must hold exactly for a family consistent to that
    degree. A large value means the local solve lost the accuracy the family promises.
    For degree 0 it checks partition of unity and ``sum dN = 0`` is not required
    (normalized SPH gradients are only used in difference form, Eq. 19).

    Every ordered tuple of factors ``s_k1 s_k2 ... s_kd`` (d = 1..degree; a monomial appears
    once per ordering of its factors) is summed as ``N_a s_k1 ... s_kd`` from the left,
    tuples in lexicographic order: the products and the order of the comparisons are those
    of the degree <= 2 check this replaces, so its values are unchanged bit for bit.
    """
    n_centers, dim = centers.shape
    n_tuples = 0
    for d in range(1, degree + 1):
        n_tuples += dim**d
    # each tuple's degree and factors (most significant digit first), listed once: the
    # integer divisions that spell them out were most of the check's time at degree 3
    # (RBF-PHS: ~10 us a center of 28 neighbours)
    tuple_degree = np.empty(n_tuples, np.int64)
    factor = np.zeros((n_tuples, max(degree, 1)), np.int64)
    q = 0
    for d in range(1, degree + 1):
        for code in range(dim**d):
            tuple_degree[q] = d
            place = dim ** (d - 1)
            for t in range(d):
                factor[q, t] = (code // place) % dim
                place //= dim
            q += 1
    s = np.empty(dim)
    gterm = np.empty(dim)
    value = np.empty(n_tuples)  # sum N_a s_k1 ... s_kd, tuple by tuple
    grad = np.empty((dim, n_tuples))  # sum h dN_a,c s_k1 ... s_kd
    for i in range(n_centers):
        value0 = 0.0
        value[:] = 0.0
        grad[:, :] = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            for k in range(dim):
                s[k] = (points[j, k] - centers[i, k]) / h
            value0 += N[p] * 1.0
            for q in range(n_tuples):
                term = N[p]
                for c in range(dim):
                    gterm[c] = h * dN[c, p]
                for t in range(tuple_degree[q]):
                    k = factor[q, t]
                    term *= s[k]
                    for c in range(dim):
                        gterm[c] *= s[k]
                value[q] += term
                for c in range(dim):
                    grad[c, q] += gterm[c]
        worst = abs(value0 - 1.0)
        q = 0
        for d in range(1, degree + 1):
            for code in range(dim**d):
                worst = max(worst, abs(value[q]))  # p(0) = 0 for every monomial of degree >= 1
                for c in range(dim):
                    # dp/ds_c(0): 1 for the monomial s_c, 0 for every other
                    expect = 1.0 if d == 1 and code == c else 0.0
                    worst = max(worst, abs(grad[c, q] - expect))
                q += 1
        out[i] = worst


def build_interpolants(
    family: str,
    centers: np.ndarray,
    points: np.ndarray,
    h: float,
    *,
    volume: np.ndarray | None = None,
    gamma: float = 0.01,
    degree: int | None = None,
    power: int = 3,
    max_condition: float = np.inf,
    max_reproduction_error: float = 1e-6,
) -> Interpolants:
    """Neighbour search plus the family's builder, with checks on the result.

    Parameters
    ----------
    family : str
        A key of :data:`FAMILIES`.
    centers, points : (n, d), (m, d) arrays
        Evaluation points and support points (the same array for collocation).
    h : float
        Support radius in coordinate units.
    volume : (m,) array, optional
        Particle volumes (SPH families); defaults to ones.
    gamma : float
        RBF shape parameter (Eqs. 40-41).
    degree : int, optional
        Polynomial degree of the basis; the family's default when None.
    power : int
        Polyharmonic spline power (rbf_phs: phi = r^power); the other families ignore it.
    max_condition : float
        Refuse local systems whose condition estimate exceeds this.
    max_reproduction_error : float
        Refuse weights that reproduce their polynomial degree worse than this (scaled
        units): a badly conditioned solve shows up here before it shows up as NaN.

    Raises
    ------
    NumericalError
        With the family, the worst condition number and where it occurred.
    """
    if family not in FAMILIES:
        raise KeyError(f"unknown interpolant family {family!r}; registered: {sorted(FAMILIES)}")
    spec = FAMILIES[family]
    degree = spec.default_degree if degree is None else int(degree)
    centers = np.ascontiguousarray(centers, dtype=np.float64)
    points = np.ascontiguousarray(points, dtype=np.float64)
    if volume is None:
        volume = np.ones(points.shape[0])
    indptr, indices = radius_neighbors(centers, points, h)
    counts = np.diff(indptr)
    if counts.size and counts.min() == 0:
        i = int(np.argmin(counts))
        raise NumericalError(
            f"{family}: center {i} at {centers[i].tolist()} has no support points within "
            f"h = {h:.4g}: increase kernel.h"
        )
    N, dN, condition = spec.build(
        centers, points, np.ascontiguousarray(volume, dtype=np.float64), indptr, indices, h,
        gamma=gamma, degree=degree, power=int(power),
    )
    reproduction = np.empty(centers.shape[0])
    polynomial_reproduction_error(centers, points, indptr, indices, N, dN, float(h), degree,
                                  reproduction)
    interp = Interpolants(family, float(h), indptr, indices, N, dN, condition, reproduction)
    _check(interp, centers, degree, max_condition, max_reproduction_error, gamma, spec)
    return interp


def _check(interp, centers, degree, max_condition, max_reproduction_error, gamma, spec):
    # NaN checks live here, outside any fastmath kernel (DESIGN, Numba facts).
    finite = np.isfinite(interp.N).all() and np.isfinite(interp.dN).all()
    worst_cond = float(np.nanmax(interp.condition)) if interp.n_centers else 1.0
    where = int(np.nanargmax(interp.condition)) if interp.n_centers else 0
    what = f"{interp.family}" + (f" (gamma = {gamma:g})" if spec.uses_gamma else "")
    if not finite or not np.isfinite(worst_cond):
        raise NumericalError(
            f"{what}: a local system is singular (condition number {worst_cond:.3g} at center "
            f"{where}, x = {centers[where].tolist()}): change kernel.h, gamma or kernel.degree"
        )
    if worst_cond > max_condition:
        raise NumericalError(
            f"{what}: local matrix condition number {worst_cond:.3g} at center {where} exceeds "
            f"kernel.max_condition = {max_condition:.3g}"
        )
    worst_rep = float(interp.reproduction_error.max()) if interp.n_centers else 0.0
    if worst_rep > max_reproduction_error:
        bad = int(np.argmax(interp.reproduction_error))
        raise NumericalError(
            f"{what}: weights reproduce degree-{degree} polynomials only to {worst_rep:.3g} "
            f"(> {max_reproduction_error:g}) at center {bad}; the local system is too badly "
            f"conditioned (condition number {interp.condition[bad]:.3g}): use "
            + ("a larger gamma, " if spec.uses_gamma else "") + "a larger kernel.h or another "
            "family"
        )
