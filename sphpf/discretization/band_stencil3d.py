"""The 3D narrow band's one shared stencil (:mod:`sphpf.discretization.band3d`): on the
cubic lattice a full stencil's interpolant weights are the same for every node, so the phi
operators (Eq. 19's three gradient rows, the Laplacian weights) are built once per (family,
spacing) over the lattice nodes within ``kernel.h`` spacings (the full sphere,
:func:`sphpf.discretization.band_stencil.lattice_weights`), then changed by the stencil's
``kind`` (:data:`KINDS`: ``plain`` keeps them), and their forward-Euler bound comes from the
Laplacian's Fourier symbol (:func:`stencil_report3d`), as the 2D band's
(:mod:`sphpf.discretization.band_stencil`).
"""

from __future__ import annotations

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


#: the 3D band stencil's kinds: each a function ``(ijk, dN, laplacian, spacing) -> (dN,
#: laplacian)`` of the built weights (``dN``: the three gradient rows); a new correction is
#: one function and one line here
KINDS = {"plain": plain,
         **{kind: moment_corrected(kind) for kind in moments3d.STENCILS if kind != "plain"}}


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
