"""The 3D narrow band's one shared stencil (:mod:`sphpf.discretization.band3d`): on the
cubic lattice a full stencil's interpolant weights are the same for every node, so the phi
operators (Eq. 19's three gradient rows, the Laplacian weights) are built once per (family,
spacing) over the lattice nodes within ``kernel.h`` spacings (the full sphere,
:func:`sphpf.discretization.band_stencil.lattice_weights`), then changed by the stencil's
``kind`` (:data:`KINDS`: ``plain`` keeps them), and their forward-Euler bound comes from the
Laplacian's Fourier symbol (:func:`stencil_report3d`), as the 2D band's
(:mod:`sphpf.discretization.band_stencil`).

``isotropic_lap4_sextic`` is the band's own kind (not a particles' ``solver.stencil``): the
shared stencil's Laplacian is the discrete Dirichlet energy's gradient, so its lattice
anisotropy shows as an anisotropic surface energy of the planar front, a spurious eps4 of
the equilibrium crystal (:func:`sextic_isotropic`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from sphpf.discretization import moments3d
from sphpf.discretization.band_stencil import lattice_weights
from sphpf.stability import StabilityReport, spectrum_report


@dataclass(frozen=True)
class Stencil3:
    """A full 3D lattice stencil's weights, shared by every band node: entry ``o`` couples
    node ``g`` to ``g + offsets[o]`` (``offsets = (dk ny + dj) nx + di``)."""

    ijk: np.ndarray  # (m, 3) integer offsets (di, dj, dk)
    offsets: np.ndarray
    dNdx: np.ndarray
    dNdy: np.ndarray
    dNdz: np.ndarray
    laplacian: np.ndarray
    radius_cells: int
    gamma: float  # the shape parameter used (after a refit), nan without one
    spread: float  # sum_j |L_ij| / |L_ii| of the row


def plain(ijk, dN, laplacian, spacing):
    """The family's weights as built."""
    return dN, laplacian


def moment_corrected(kind: str):
    """The weights made exact on :data:`sphpf.discretization.moments3d.CONDITIONS` [kind]
    (the 3D lattice particles' ``solver.stencil`` corrections, applied to the band's one
    row): ``isotropic`` direction-free at O(s^2), ``fourth`` fourth order, ``isotropic_lap4``
    the isotropic gradient with the fourth-order Laplacian."""
    def correct(ijk, dN, laplacian, spacing):
        dN, laplacian = moments3d.corrected(kind, ijk.astype(np.float64),
                                            np.array([0, len(ijk)], dtype=np.int64),
                                            np.array(dN), laplacian, spacing)
        return list(dN), laplacian
    return correct


def harmonic_values(offsets: np.ndarray, degree: int) -> np.ndarray:
    """A basis of the harmonic homogeneous polynomials of ``degree`` (``2 degree + 1`` of
    them: the null space of the Laplacian from degree to degree - 2, by SVD) evaluated at
    ``offsets`` (rows): ``(2 degree + 1, len(offsets))``."""
    exponents = [e for e in itertools.product(range(degree + 1), repeat=3) if sum(e) == degree]
    lower = {e: i for i, e in enumerate(
        e for e in itertools.product(range(degree - 1), repeat=3) if sum(e) == degree - 2)}
    laplace = np.zeros((len(lower), len(exponents)))
    for j, e in enumerate(exponents):
        for axis in range(3):
            if e[axis] >= 2:
                f = list(e)
                f[axis] -= 2
                laplace[lower[tuple(f)], j] += e[axis] * (e[axis] - 1)
    harmonic = np.linalg.svd(laplace)[2][len(lower):]  # the rows past the rank: its null space
    values = np.prod(offsets[None, :, :] ** np.array(exponents)[:, None, :], axis=2)
    return harmonic @ values


def sextic_isotropic(ijk, dN, laplacian, spacing):
    """``isotropic_lap4``'s gradient rows; its fourth-order Laplacian changed least (M2 of
    :mod:`sphpf.discretization.moments3d`) so that its sixth moments become isotropic too.

    Why: a fourth-order row's leading error is ``s^4 / 720 sum_o w_o (o . grad)^6``. On the
    cubic lattice the sextic ``sum_o w_o (o . k)^6`` splits as ``H6 + r^2 H4 + r^4 H2 +
    r^6 H0`` (H_l the harmonic polynomials of degree l); its cubic-invariant parts in H6 and
    r^2 H4 are the h^4 lattice anisotropy, which on the planar front is a surface energy
    varying with the front's direction: with eps4 = 0 the crystal's spurious eps4
    (-1.7e-4 at 0.8 W0 with ``isotropic_lap4``'s weights, falling as s^4). Making the row
    exact (zero) on the 13 harmonic sextics and on ``r^2`` times the 9 harmonic quartics
    leaves ``-s^4 / 90 lap^3``, direction-free: the planar fronts' energy anisotropy falls
    from -1.70e-4 to -3.2e-5 at 0.8 W0, as s^6 (:func:`front_eps4`), and the crystal's
    spurious eps4 from -1.65e-4 to -2.1e-5 (``benchmarks/particles3d_anisotropy.py``). A
    sixth-order Laplacian is out of reach on the ball of radius 2.5: ``x^2 (x^2 - 1) (x^2 -
    4)`` is zero on every offset, so the row cannot be exact on x^2, x^4 and x^6 together;
    exact on x^2 and x^4 it has ``sum_o w_o o_x^6 = -8`` whatever its weights, hence the
    -1/90. (The conditions are dependent on the 81 offsets but consistent: the least change
    is the minimum-norm solution.)"""
    dN, _ = moment_corrected("isotropic_lap4")(ijk, dN, laplacian, spacing)
    offsets = ijk.astype(np.float64)
    self_pair = ~np.any(ijk != 0, axis=1)
    monomials = np.prod(offsets[:, None, :] ** moments3d.MONOMIALS[None, :, :], axis=2)
    kept = np.array(moments3d.CONDITIONS["fourth"][1])  # degree <= 2 and every quartic
    basis = np.vstack([kept @ monomials.T, harmonic_values(offsets, 6),
                       (offsets**2).sum(axis=1) * harmonic_values(offsets, 4)])
    basis[:, self_pair] = 0.0  # the self pair: differences only, left as it is
    targets = np.concatenate([moments3d.exact_values(kept, "laplacian"),
                              np.zeros(len(basis) - len(kept))])
    weights = spacing**2 * np.asarray(laplacian, dtype=np.float64)
    change = np.linalg.lstsq(basis, targets - basis @ weights, rcond=None)[0]
    weights = weights + change
    residual = float(np.max(np.abs(targets - basis @ weights)))
    if not residual < 1e-8:
        raise ValueError(f"3D band stencil isotropic_lap4_sextic: its Laplacian misses its "
                         f"moment conditions by {residual:.2g} (a full ball of radius >= 2 "
                         "lattice spacings meets them)")
    return dN, weights / spacing**2


#: the 3D band stencil's kinds: each a function ``(ijk, dN, laplacian, spacing) -> (dN,
#: laplacian)`` of the built weights (``dN``: the three gradient rows); a new correction is
#: one function and one line here
KINDS = {"plain": plain,
         **{kind: moment_corrected(kind) for kind in moments3d.STENCILS if kind != "plain"},
         "isotropic_lap4_sextic": sextic_isotropic}


def lattice_stencil3d(kernel, spacing: float, nx: int, ny: int,
                      kind: str = "plain") -> Stencil3:
    """The 3D band's phi operators, built once (module docstring); ``nx``, ``ny``: the key
    grid's extents (for the flat offsets); ``kind``: one of :data:`KINDS`."""
    if kind not in KINDS:
        raise ValueError(f"3D band stencil kind {kind!r}: one of {tuple(KINDS)}")
    ijk, dN, lap, r, gamma, spread = lattice_weights(kernel, spacing, 3)
    dN, lap = KINDS[kind](ijk, list(dN), lap, spacing)
    offsets = (ijk[:, 2] * ny + ijk[:, 1]) * nx + ijk[:, 0]
    return Stencil3(ijk, np.ascontiguousarray(offsets, dtype=np.int64),
                    *(np.ascontiguousarray(d, dtype=np.float64) for d in dN),
                    np.ascontiguousarray(lap, dtype=np.float64), r, gamma, spread)


def stencil_report3d(stencil: Stencil3, n: int = 16) -> StabilityReport:
    """Forward-Euler stability of the band's unit Laplacian from its symbol
    ``sum_o w_o (exp(i k . o) - 1)`` at the ``n^3`` wavenumbers of an ``n^3`` periodic
    patch (the circulant operator's eigenvalues, as
    :func:`sphpf.discretization.band_stencil.stencil_report`); Gershgorin's bound beside it."""
    waves = 2.0 * np.pi * np.arange(n) / n
    k = np.column_stack([w.ravel() for w in np.meshgrid(waves, waves, waves)])
    off = np.any(stencil.ijk != 0, axis=1)
    weights = stencil.laplacian[off]
    eig = (np.exp(1j * (k @ stencil.ijk[off].T)) - 1.0) @ weights
    worst = float(weights.sum() + np.abs(weights).sum())
    return spectrum_report(eig, 2.0 / worst if worst > 0 else np.inf, "symbol")


#: the cube's symmetry directions the crystal's estimator reads
#: (:data:`sphpf.crystal_shape.FAMILY_FACTORS`), as integer lattice vectors
FRONT_DIRECTIONS = {"100": (1, 0, 0), "110": (1, 1, 0), "111": (1, 1, 1)}


def front_energy(ijk: np.ndarray, laplacian: np.ndarray, spacing: float, direction,
                 half_width: float = 12.0, tol: float = 1e-12) -> float:
    """The surface energy of the planar equilibrium front of the Karma-Rappel phase field
    (W0 = 1, eps4 = 0, U = 0) on the lattice with a Laplacian of weights ``laplacian`` over
    the offsets ``ijk`` (in 1 / length^2 at ``spacing``; symmetric, ``w_o = w_-o``), the front
    normal to the lattice vector ``direction``.

    The Laplacian is minus the gradient of the discrete energy ``F = sum_g s^3 [1/4 sum_o
    w_o (phi_{g+o} - phi_g)^2 + f(phi_g)]``, ``f = -phi^2 / 2 + phi^4 / 4`` (KR3's double
    well, U = 0), so a phi step of the band (eps4 = 0) descends F. A front normal to ``m``
    (integer, ``|m|^2 = 1, 2, 3``) is a function of the lattice plane ``p = m . g``, the
    planes ``s / |m|`` apart: its equilibrium solves the 1D problem ``sum_o w_o
    (phi_{p + m.o} - phi_p) + phi_p - phi_p^3 = 0`` (Newton to ``tol`` times ``1 + sum_o
    |w_o|``, phi odd about the midpoint of two planes, -1 and 1 beyond ``half_width``), and
    the energy is ``s / |m| sum_p [1/4 sum_o w_o (phi_{p+m.o} - phi_p)^2 + f(phi_p) -
    f(1)]``; the continuum value is
    ``2 sqrt(2) / 3``. In the sharp-interface limit the equilibrium crystal is the Wulff
    shape of this energy, whose radius along each symmetry direction is proportional to the
    energy there: :func:`front_eps4` reads the crystal's spurious eps4 from it."""
    m = np.asarray(direction, dtype=np.int64)
    shift = ijk @ m
    keep = np.any(ijk != 0, axis=1)
    shift, w = shift[keep], np.asarray(laplacian, dtype=np.float64)[keep]
    delta = spacing / math.sqrt(float(m @ m))
    half = int(math.ceil(half_width / delta))
    reach = int(np.abs(shift).max())
    xi = (np.arange(half) + 0.5) * delta  # the planes at xi >= 0 (phi odd: -phi at -xi)
    phi = np.tanh(xi / math.sqrt(2.0))
    planes = np.arange(2 * half)  # index of plane xi = (p - half + 1/2) delta

    def whole(upper):
        return np.concatenate([-np.ones(reach), -upper[::-1], upper, np.ones(reach)])

    # d(residual)/d(phi) of the pair terms over the whole row (the odd mirror folds it)
    coupling = np.zeros((2 * half, 2 * half + 2 * reach))
    for so, wo in zip(shift, w, strict=True):
        coupling[planes, planes + reach + so] += wo
        coupling[planes, planes + reach] -= wo
    fold = coupling[half:, reach + half:reach + 2 * half] - \
        coupling[half:, reach:reach + half][:, ::-1]
    scale = 1.0 + np.abs(w).sum()  # the residual's round-off grows with the weights
    for _ in range(50):
        full = whole(phi)
        pairs = coupling[half:] @ full
        residual = pairs + phi - phi**3
        if np.max(np.abs(residual)) < tol * scale:
            break
        phi = phi - np.linalg.solve(fold + np.diag(1.0 - 3.0 * phi**2), residual)
    else:
        raise ValueError(f"front_energy: Newton did not converge (residual "
                         f"{np.max(np.abs(residual)):.2g})")
    full = whole(phi)
    inner = full[reach:reach + 2 * half]
    gradient = sum(wo * (full[reach + so:reach + so + 2 * half] - inner) ** 2
                   for so, wo in zip(shift, w, strict=True))
    well = -0.5 * inner**2 + 0.25 * inner**4 + 0.25
    return float(delta * np.sum(0.25 * gradient + well))


def front_eps4(ijk: np.ndarray, laplacian: np.ndarray, spacing: float) -> dict:
    """The spurious eps4 a Laplacian gives the equilibrium crystal at eps4 = 0: the
    front energies ``sigma_k`` along <100>, <110>, <111> (:func:`front_energy`) fitted as
    the crystal's radii are (:func:`sphpf.crystal_shape.fit_eps4`: ``sigma_k = A (1 +
    eps4 c_k)``). Measured against the crystal's own (``benchmarks/particles3d_anisotropy.
    py``, R0 = 16, 0.8 W0): 7-point grid -0.00290 (crystal -0.00285), 19-point -0.000080
    (-0.000101), the band's isotropic_lap4 -0.000170 (-0.000165)."""
    from sphpf.crystal_shape import fit_eps4

    sigma = {key: np.array([front_energy(ijk, laplacian, spacing, m)])
             for key, m in FRONT_DIRECTIONS.items()}
    fit = fit_eps4(sigma)
    return {"eps4": fit["eps4"], **{key: float(v[0]) for key, v in sigma.items()}}
