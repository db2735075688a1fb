"""Moment-corrected operators of 3D lattice particles (``solver.stencil``), the 3D counterpart
of the 2D band's isotropic stencil (:func:`sphpf.discretization.band_stencil.isotropic`).

Each row's weights, in lattice units (``w = s dN`` for a derivative row, ``w = s^2 L`` for
the Laplacian, offsets ``d_j = (x_j - x_i) / s``), are changed least in the sum of squares
over the row's neighbours so that the row becomes exact on a set of polynomials ``p``::

    sum_j w_j p(d_j) = D p(0)        (D = d/dx, d/dy, d/dz, or the Laplacian)        (M1)

Least change under the linear conditions ``B w = b`` (``B_kj = p_k(d_j)``) is one
projection::

    w' = w + B^T (B B^T)^{-1} (b - B w)                                             (M2)

The kinds (``STENCILS``):

- ``isotropic``: the degree <= 2 polynomials (the weights' own consistency, kept) and the
  7 harmonic cubics (gradient rows) or the 9 harmonic quartics (Laplacian). On the cubic
  lattice a row's third (fourth) moment tensor has the lattice's cubic symmetry; annihilating
  the harmonic part leaves only its trace, so the O(s^2) error becomes c s^2 d/dx lap f
  (gradient) and c' s^2 lap lap f (Laplacian): the same in every direction. (The cubics
  split as H3 + r^2 H1, the quartics as H4 + r^2 H2 + r^4 H0; a cubic-invariant functional
  on H2 is zero, so only r^2 H1 and r^4 H0 remain.)
- ``fourth``: all cubics (gradient) and all quartics (Laplacian). With the full symmetric
  stencils of the lattice the even moments of a gradient row and the odd ones of the
  Laplacian vanish, so both become fourth order: no O(s^2) error at all, isotropic or not.
- ``isotropic_lap4``: the gradient rows ``isotropic``'s, the Laplacian ``fourth``'s (both
  direction-free at O(s^2)).

The constant needs no condition: every operator acts on differences ``f_j - f_i``, and the
self pair (``d = 0``) is left as it is.

Which one: measured on the Karma-Rappel equilibrium crystal at 0.8 W0
(``benchmarks/particles3d_anisotropy.py``, MLS-S4, kernel.h 2.5; R0 = 8, input eps4 0.0171):
plain +6.7 %, isotropic -2.8 %, fourth -4.1 %, isotropic_lap4 -1.6 % (R0 = 16: -0.63 %,
plain +8.2 %). At this spacing the interface's profile reaches k s ~ 1.5, past the small-k
expansion the conditions act on; there the fourth-order gradient's symbol falls below the
isotropic one's and lowers the effective eps4, the fourth-order Laplacian raises it, so the
pair is ``auto``'s (AUTO_3D).
"""

from __future__ import annotations

import itertools

import numpy as np
from numba import njit

from sphpf import ConfigError

#: ``solver.stencil=auto``'s stencil on 3D lattice particles (the measured best: module docstring)
AUTO_3D = "isotropic_lap4"

#: the 3D particles' stencils: the kernel's weights as built, isotropic at O(s^2), fourth
#: order, or the gradient isotropic and the Laplacian fourth order (CONDITIONS)
STENCILS = ("plain", "isotropic", "fourth", "isotropic_lap4")

#: exponents (a, b, c) of the monomials x^a y^b z^c of degree 1-4, the columns of COEFFICIENTS
MONOMIALS = np.array([e for degree in range(1, 5) for e in itertools.product(range(5), repeat=3)
                      if sum(e) == degree], dtype=np.int64)


def resolved(stencil: str) -> str:
    """``solver.stencil`` for the 3D phase field on lattice particles: ``auto`` is AUTO_3D."""
    return AUTO_3D if stencil == "auto" else stencil


def _column(exponents) -> int:
    """The column of MONOMIALS holding ``x^a y^b z^c``."""
    return int(np.flatnonzero((MONOMIALS == np.asarray(exponents)).all(axis=1))[0])


def _polynomial(terms: dict[tuple[int, int, int], float]) -> np.ndarray:
    """The coefficient row of ``sum c x^a y^b z^c`` over MONOMIALS."""
    row = np.zeros(len(MONOMIALS))
    for exponents, coefficient in terms.items():
        row[_column(exponents)] = coefficient
    return row


def _monomials(degree: int) -> list[np.ndarray]:
    return [_polynomial({tuple(e): 1.0}) for e in MONOMIALS if e.sum() == degree]


#: x, y, z and the six quadratics: the weights' own consistency, kept by every correction
UP_TO_QUADRATIC = _monomials(1) + _monomials(2)

#: a basis of the harmonic cubics (lap p = 0, 7 of the 10): xyz, x (y^2 - z^2) and its two
#: cyclic images, x (2 x^2 - 3 y^2 - 3 z^2) and its two cyclic images
HARMONIC_CUBICS = [_polynomial({(1, 1, 1): 1.0})] + [
    _polynomial(terms) for terms in (
        {(1, 2, 0): 1.0, (1, 0, 2): -1.0}, {(0, 1, 2): 1.0, (2, 1, 0): -1.0},
        {(2, 0, 1): 1.0, (0, 2, 1): -1.0},
        {(3, 0, 0): 2.0, (1, 2, 0): -3.0, (1, 0, 2): -3.0},
        {(0, 3, 0): 2.0, (0, 1, 2): -3.0, (2, 1, 0): -3.0},
        {(0, 0, 3): 2.0, (2, 0, 1): -3.0, (0, 2, 1): -3.0})]

#: a basis of the harmonic quartics (9 of the 15): x y (x^2 - y^2) and its cyclic images,
#: x y (6 z^2 - x^2 - y^2) and its cyclic images, x^4 - 6 x^2 y^2 + y^4, y^4 - 6 y^2 z^2 + z^4,
#: and the cubic invariant x^4 + y^4 + z^4 - 3 (x^2 y^2 + y^2 z^2 + z^2 x^2)
HARMONIC_QUARTICS = [_polynomial(terms) for terms in (
    {(3, 1, 0): 1.0, (1, 3, 0): -1.0}, {(0, 3, 1): 1.0, (0, 1, 3): -1.0},
    {(1, 0, 3): 1.0, (3, 0, 1): -1.0},
    {(1, 1, 2): 6.0, (3, 1, 0): -1.0, (1, 3, 0): -1.0},
    {(2, 1, 1): 6.0, (0, 3, 1): -1.0, (0, 1, 3): -1.0},
    {(1, 2, 1): 6.0, (1, 0, 3): -1.0, (3, 0, 1): -1.0},
    {(4, 0, 0): 1.0, (2, 2, 0): -6.0, (0, 4, 0): 1.0},
    {(0, 4, 0): 1.0, (0, 2, 2): -6.0, (0, 0, 4): 1.0},
    {(4, 0, 0): 1.0, (0, 4, 0): 1.0, (0, 0, 4): 1.0, (2, 2, 0): -3.0, (0, 2, 2): -3.0,
     (2, 0, 2): -3.0})]

#: the conditions (M1) of each kind: (gradient rows' polynomials, Laplacian rows')
CONDITIONS = {
    "isotropic": (UP_TO_QUADRATIC + HARMONIC_CUBICS, UP_TO_QUADRATIC + HARMONIC_QUARTICS),
    "fourth": (UP_TO_QUADRATIC + _monomials(3), UP_TO_QUADRATIC + _monomials(4)),
    "isotropic_lap4": (UP_TO_QUADRATIC + HARMONIC_CUBICS, UP_TO_QUADRATIC + _monomials(4)),
}


def exact_values(polynomials: np.ndarray, operator: str) -> np.ndarray:
    """``D p(0)`` of each polynomial (rows over MONOMIALS): ``dx``, ``dy``, ``dz`` take the
    coefficient of x, y or z, ``laplacian`` twice the sum of x^2's, y^2's and z^2's (M1)."""
    unit = np.eye(3, dtype=np.int64)
    if operator == "laplacian":
        return 2.0 * polynomials[:, [_column(2 * unit[k]) for k in range(3)]].sum(axis=1)
    return polynomials[:, _column(unit["xyz".index(operator[1])])].copy()


@njit(cache=True)
def _least_change(indptr, offsets, weights, coefficients, exponents, targets, out):
    """(M2) row by row: ``out`` the corrected weights; returns the largest residual
    ``|B w' - b|`` over the rows (the correction's check)."""
    n_poly, n_monomial = coefficients.shape
    worst = 0.0
    for i in range(indptr.shape[0] - 1):
        start, stop = indptr[i], indptr[i + 1]
        basis = np.zeros((n_poly, stop - start))
        for p in range(start, stop):
            d0, d1, d2 = offsets[p, 0], offsets[p, 1], offsets[p, 2]
            if d0 == 0.0 and d1 == 0.0 and d2 == 0.0:
                continue  # the self pair: differences only
            for m in range(n_monomial):
                value = d0 ** exponents[m, 0] * d1 ** exponents[m, 1] * d2 ** exponents[m, 2]
                for k in range(n_poly):
                    basis[k, p - start] += coefficients[k, m] * value
        w = weights[start:stop]
        residual = targets - basis @ w
        change = basis.T @ np.linalg.solve(basis @ basis.T, residual)
        for p in range(start, stop):
            out[p] = w[p - start] + change[p - start]
        left = np.max(np.abs(targets - basis @ out[start:stop]))
        worst = max(worst, left)
    return worst


def lattice_offsets(centres: np.ndarray, points: np.ndarray, indptr: np.ndarray,
                    indices: np.ndarray, spacing: float) -> np.ndarray:
    """``(nnz, 3)`` offsets of each row's neighbours in lattice units, ``(x_j - x_i) / s``;
    ConfigError (naming ``solver.stencil``) where they are not whole numbers: the moment
    conditions' isotropy argument needs the cubic lattice's symmetric rows."""
    rows = np.repeat(np.arange(len(indptr) - 1), np.diff(indptr))
    offsets = (points[indices] - centres[rows]) / spacing
    off_lattice = float(np.max(np.abs(offsets - np.rint(offsets)), initial=0.0))
    if off_lattice > 1e-6:
        raise ConfigError(f"solver.stencil is not allowed on these particles: a corrected "
                          f"stencil needs lattice particles (particles=lattice, jitter 0; an "
                          f"offset is {off_lattice:.2g} spacings off the lattice)")
    return np.rint(offsets)


def corrected(kind: str, offsets: np.ndarray, indptr: np.ndarray, dN: np.ndarray,
              laplacian: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """The rows' gradient weights ``dN`` (3, nnz) and Laplacian weights made exact on
    CONDITIONS[kind] by (M2), in lattice units and back. ``offsets``: :func:`lattice_offsets`."""
    if kind not in CONDITIONS:
        raise ValueError(f"stencil kind {kind!r}: one of {tuple(CONDITIONS)}")
    gradient_polys, laplacian_polys = (np.array(p) for p in CONDITIONS[kind])
    offsets = np.ascontiguousarray(offsets, dtype=np.float64)
    indptr = np.ascontiguousarray(indptr, dtype=np.int64)

    def least_change(weights, polynomials, operator):
        out = np.empty(len(weights))
        try:
            worst = _least_change(indptr, offsets, np.ascontiguousarray(weights), polynomials,
                                  MONOMIALS, exact_values(polynomials, operator), out)
        except np.linalg.LinAlgError:
            worst = np.inf  # B B^T singular: a row too small for its conditions
        if not worst < 1e-8:
            raise ConfigError(f"solver.stencil = {kind!r} is not allowed on these particles: "
                              f"a row cannot meet its moment conditions (residual {worst:.2g};"
                              " they need full lattice stencils)")
        return out

    new_dN = np.empty_like(dN)
    for axis, name in enumerate(("dx", "dy", "dz")):
        new_dN[axis] = least_change(spacing * dN[axis], gradient_polys, name) / spacing
    lap = least_change(spacing**2 * laplacian, laplacian_polys, "laplacian") / spacing**2
    return new_dN, lap
