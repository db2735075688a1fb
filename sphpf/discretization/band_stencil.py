"""The narrow band's one shared stencil (paper section 3): on a uniform lattice a full
stencil's interpolant weights are the same for every node, so the psi operators (gradient
Eq. 19, Laplacian weights) are built once per (family, spacing) (:func:`lattice_stencil`),
optionally made isotropic in their leading error (:func:`isotropic`), and their
forward-Euler bound comes from the operator's Fourier symbol on a periodic patch
(:func:`stencil_report`). The band's lattice and index sets: :mod:`sphpf.discretization.band`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sphpf.approx import FAMILIES, build_interpolants
from sphpf.operators import laplacian_weights
from sphpf.stability import StabilityReport, spectrum_report


@dataclass(frozen=True)
class Stencil:
    """A full lattice stencil's weights, shared by every band node (Eq. 19 and the
    Laplacian weights of ``kernel.laplacian``): entry ``o`` couples node ``g`` to
    ``g + offsets[o]``."""

    di: np.ndarray
    dj: np.ndarray
    offsets: np.ndarray  # flat offsets dj * nx + di
    dNdx: np.ndarray
    dNdy: np.ndarray
    laplacian: np.ndarray
    radius_cells: int
    gamma: float  # the shape parameter used (after a refit), nan without one
    spread: float  # sum_j |L_ij| / |L_ii| of the row

    @property
    def points(self) -> np.ndarray:
        return np.column_stack([self.di, self.dj]).astype(float)


#: stencils of the band: the family's weights as built, or made isotropic (:func:`isotropic`)
STENCILS = ("plain", "isotropic")


def lattice_stencil(kernel, spacing: float, nx: int, kind: str = "plain") -> Stencil:
    """The band's psi operators, built once: the kernel family's interpolants of the node at
    the origin over the lattice nodes within ``kernel.h`` band spacings. A near-flat RBF row
    whose spread exceeds ``kernel.max_spread`` is refitted with gamma moved away from the
    flat limit, as on the domain particles (:mod:`sphpf.discretization.refit`). ``kind``
    ``isotropic`` then corrects the weights so that their leading error does not depend on
    the direction (:func:`isotropic`)."""
    if kind not in STENCILS:
        raise ValueError(f"stencil kind {kind!r}: one of {STENCILS}")
    ij, dN, lap, r, gamma, spread = lattice_weights(kernel, spacing, 2)
    dNdx, dNdy = dN[0], dN[1]
    if kind == "isotropic":
        dNdx, dNdy, lap = isotropic(ij, dNdx, dNdy, lap, spacing)
    return Stencil(ij[:, 0], ij[:, 1], ij[:, 1] * nx + ij[:, 0], np.ascontiguousarray(dNdx),
                   np.ascontiguousarray(dNdy), np.ascontiguousarray(lap), r, gamma, spread)


def lattice_weights(kernel, spacing: float, dim: int):
    """``(ij, dN, laplacian, radius_cells, gamma, spread)``: the kernel family's interpolant
    of the node at the origin over the lattice nodes within ``kernel.h`` spacings in ``dim``
    dimensions (``ij``: their integer offsets, the first axis fastest; ``dN``: one derivative
    array per axis), refitted as :func:`lattice_stencil` says. The 2D band's stencil and the
    3D band's (:mod:`sphpf.discretization.band_stencil3d`) are built by it."""
    family = FAMILIES[kernel.family]
    r = int(math.floor(kernel.h * (1.0 + 1e-10)))
    # the first axis fastest: in 2D np.meshgrid's default (x, y) order
    axes = np.meshgrid(*[np.arange(-r, r + 1)] * dim, indexing="ij")[::-1]
    keep = sum(a**2 for a in axes) <= (kernel.h * (1.0 + 1e-10)) ** 2
    patch = np.column_stack([a[keep] for a in axes]) * spacing
    centre = np.zeros((1, dim))
    gamma = float(kernel.gamma) if family.uses_gamma else math.nan
    for attempt in range(kernel.refit_steps + 1):
        interp = build_interpolants(
            kernel.family, centre, patch, kernel.h * spacing, volume=np.full(len(patch),
                                                                              spacing**dim),
            gamma=gamma if family.uses_gamma else 0.01, degree=kernel.degree, power=kernel.power,
            max_condition=kernel.max_condition,
            max_reproduction_error=kernel.max_reproduction_error)
        lap = laplacian_weights(centre, patch, interp, kernel.laplacian)
        pts = patch[interp.indices]
        self_pair = np.all(pts == 0.0, axis=1)
        diagonal = abs(lap[~self_pair].sum())
        spread = float(np.abs(lap[~self_pair]).sum() / diagonal)
        if not family.uses_gamma or kernel.max_spread is None or spread <= kernel.max_spread \
                or attempt == kernel.refit_steps:
            break
        gamma *= family.sharper
    ij = np.rint(pts / spacing).astype(np.int64)
    return ij, interp.dN, lap, r, gamma, spread


def isotropic(ij: np.ndarray, dNdx: np.ndarray, dNdy: np.ndarray, laplacian: np.ndarray,
              spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The stencil's weights, changed least (in the sum of squares over the neighbours) so
    that they stay exact on the polynomials of degree <= 2 and become exact on the harmonic
    polynomials Re z^3, Im z^3 (gradient) and Re z^4, Im z^4 (Laplacian), z = x + i y.

    Why: on a square lattice the weights' third moments (gradient) and fourth moments
    (Laplacian) are 4-fold symmetric tensors, so their O(h^2) error terms prefer the axes
    (MLS-S4: the gradient's error along an axis is twice that along a diagonal). A 4-fold
    symmetric tensor of that rank is isotropic exactly when it annihilates those harmonic
    polynomials, so the errors become c h^2 grad(lap f) and c' h^2 lap(lap f), the same in
    every direction; the direction enters at O(h^4). This is the lattice's cure for grid
    anisotropy in a dendrite's growth (Karma and Rappel's isotropic stencils), here as
    moment conditions on any family's weights. The constant mode needs no condition: the
    operators act on differences ``f_j - f_i``."""
    x, y = ij[:, 0].astype(float), ij[:, 1].astype(float)  # lattice units
    neighbour = (x != 0.0) | (y != 0.0)
    quadratic = [x, y, x * x, x * y, y * y]
    cubic = [x**3 - 3 * x * y * y, 3 * x * x * y - y**3]
    quartic = [x**4 - 6 * x * x * y * y + y**4, x**3 * y - x * y**3]

    def least_change(weights, polynomials, exact):
        basis = np.array(polynomials)[:, neighbour]
        residual = np.asarray(exact, float) - basis @ weights[neighbour]
        out = weights.copy()
        out[neighbour] += basis.T @ np.linalg.solve(basis @ basis.T, residual)
        return out

    # in lattice units the weights are spacing * dN and spacing^2 * L
    zeros = [0.0] * 6
    gx = least_change(spacing * dNdx, quadratic + cubic, [1.0] + zeros) / spacing
    gy = least_change(spacing * dNdy, quadratic + cubic, [0.0, 1.0] + zeros[1:]) / spacing
    lap = least_change(spacing**2 * laplacian, quadratic + quartic,
                       [0.0, 0.0, 2.0, 0.0, 2.0, 0.0, 0.0]) / spacing**2
    return gx, gy, lap


def stencil_report(stencil: Stencil, n: int = 32) -> StabilityReport:
    """Forward-Euler stability of the band's unit Laplacian: its operator on an ``n x n``
    periodic lattice patch (the symbol of the lattice operator, sampled; an active set is a
    principal submatrix of it, and the weights are symmetric on a lattice). The patch's
    operator is circulant, so its eigenvalues are the symbol
    ``sum_o w_o (exp(i k . o) - 1)`` at the patch's ``n^2`` wavenumbers: no dense
    eigensolve (0.5-1 s of every band run at n = 32)."""
    waves = 2.0 * np.pi * np.arange(n) / n
    kx, ky = (w.ravel() for w in np.meshgrid(waves, waves))
    off = (stencil.di != 0) | (stencil.dj != 0)
    phase = np.outer(kx, stencil.di[off]) + np.outer(ky, stencil.dj[off])
    weights = stencil.laplacian[off]
    eig = (np.exp(1j * phase) - 1.0) @ weights
    # Gershgorin's bound (stability.gershgorin_dt): every row of the patch is the stencil
    worst = float(weights.sum() + np.abs(weights).sum())
    return spectrum_report(eig, 2.0 / worst if worst > 0 else np.inf, "symbol")
