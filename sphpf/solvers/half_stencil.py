"""A 3D lattice stencil folded onto its pairs of opposite offsets (the 3D band's kernels,
:mod:`sphpf.solvers.band3d`, sum over half the stencil: an odd weight's sum
``sum_o (f_{g+o} - f_g) dN_o`` is ``sum_p dN_p (f_{g+o_p} - f_{g-o_p})``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class HalfStencil3:
    """A stencil's offsets paired with their opposites: entry ``p`` is the pair ``g +
    offsets[p]``, ``g - offsets[p]`` (one of each pair, the origin left out), with the
    gradient rows' odd part ``(dN_o - dN_{-o}) / 2`` and the Laplacian's even part ``(L_o +
    L_{-o}) / 2``. A sum ``sum_o (f_{g+o} - f_g) dN_o`` is ``sum_p dN_p (f_{g+o_p} -
    f_{g-o_p})`` for odd weights: half the pairs, f_g cancels."""

    offsets: np.ndarray
    dNdx: np.ndarray
    dNdy: np.ndarray
    dNdz: np.ndarray
    laplacian: np.ndarray


#: a stencil is symmetric under o -> -o when its weights' wrong-parity part is below this
#: fraction of their largest (round-off of the fits: about 1e-16 measured)
SYMMETRY_TOL = 1e-10


def half_stencil(stencil) -> HalfStencil3:
    """The :class:`HalfStencil3` of ``stencil`` (a :class:`sphpf.discretization.
    band_stencil3d.Stencil3`); refused (ValueError) unless its gradient
    rows are odd and its Laplacian even under ``o -> -o`` (every lattice stencil here is:
    the lattice and the fits are centrally symmetric)."""
    ijk = stencil.ijk
    index = {tuple(row): o for o, row in enumerate(ijk.tolist())}
    opposite = np.array([index.get(tuple(row), -1) for row in (-ijk).tolist()])
    if (opposite < 0).any():
        raise ValueError("the 3D band stencil is not centrally symmetric (an offset lacks its "
                         "opposite)")
    key = (ijk[:, 2], ijk[:, 1], ijk[:, 0])  # the first nonzero of (dk, dj, di) positive
    keep = np.flatnonzero((key[0] > 0) | ((key[0] == 0) & (key[1] > 0))
                          | ((key[0] == 0) & (key[1] == 0) & (key[2] > 0)))
    rows = [stencil.dNdx, stencil.dNdy, stencil.dNdz]
    scale = max(float(np.abs(np.concatenate(rows)).max()), 1e-300)
    if any(np.abs(d + d[opposite]).max() > SYMMETRY_TOL * scale for d in rows) or \
            np.abs(stencil.laplacian - stencil.laplacian[opposite]).max() > \
            SYMMETRY_TOL * np.abs(stencil.laplacian).max():
        raise ValueError("the 3D band stencil's gradient rows are not odd (or its Laplacian "
                         "not even) under o -> -o")
    half = opposite[keep]
    return HalfStencil3(np.ascontiguousarray(stencil.offsets[keep]),
                        *(np.ascontiguousarray(0.5 * (d[keep] - d[half])) for d in rows),
                        np.ascontiguousarray(0.5 * (stencil.laplacian[keep]
                                                    + stencil.laplacian[half])))
