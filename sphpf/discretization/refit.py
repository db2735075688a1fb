"""The refit of oscillating near-flat RBF Laplacian rows.

Near-flat RBF (gamma = 0.01 for the Gaussian) is very accurate on most stencils but on a few
(nearly lattice-like patches of a mesh, lattice points cut by a curved wall) its flat limit
is ill-posed and the weights oscillate: Laplacian rows with |weights| far above their
diagonal. A handful of such rows next to each other carry a mode that grows at any dt (on
the disk mesh at spacing 0.04, max Re(lambda) = 496 from ten particles). Those rows are
refitted with gamma moved 10x away from the flat limit (``kernel.max_spread``,
``kernel.refit_steps``): a local shape parameter, as in variable-shape RBF methods. The
rest keep the configured gamma; ``Discretization.gamma`` records each row's.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from sphpf.approx import FAMILIES, Interpolants
from sphpf.boundary.maps import GhostMap
from sphpf.discretization.components import interpolants
from sphpf.operators import folded_laplacian, laplacian_weights, row_spread
from sphpf.particles import ParticleSet


def _positions(indptr: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """CSR positions of the entries of ``rows``, row after row."""
    counts = indptr[rows + 1] - indptr[rows]
    starts = np.repeat(indptr[rows] - np.r_[0, np.cumsum(counts)[:-1]], counts)
    return starts + np.arange(counts.sum())


def refit_oscillating_rows(config, particles: ParticleSet, ghosts: GhostMap,
                           interp: Interpolants, weights: np.ndarray,
                           ghost_matrix: sp.csr_matrix):
    """Refit the rows whose Laplacian spread exceeds ``kernel.max_spread`` (module docstring).

    Returns the interpolants, the Laplacian weights (``interp``'s and ``weights``' own
    arrays, the refitted rows written into them) and each row's gamma (None for families
    without a shape parameter).
    """
    kernel, family = config.kernel, FAMILIES[config.kernel.family]
    if not family.uses_gamma:
        return interp, weights, None
    n = len(particles)
    gamma = np.full(n, float(kernel.gamma))
    if kernel.max_spread is None:
        return interp, weights, gamma
    points = np.vstack([particles.x, ghosts.x])
    # the refitted rows are written into the arrays of ``interp`` and ``weights``, which
    # the caller (discretize) owns: a copy of every pair array (32 bytes a pair) was this
    # build's peak (issue 10)
    N, dN, condition, reproduction = interp.N, interp.dN, interp.condition, \
        interp.reproduction_error
    for _ in range(kernel.refit_steps):
        spread = row_spread(folded_laplacian(interp.indptr, interp.indices, weights,
                                             ghost_matrix, n))
        rows = np.flatnonzero(spread > kernel.max_spread)
        if not rows.size:
            break
        # a row's spread depends on its own weights only: the flagged rows share one gamma
        gamma[rows] *= family.sharper
        for value in np.unique(gamma[rows]):
            group = rows[gamma[rows] == value]
            refit = interpolants(config, particles, ghosts, group, float(value))
            positions = _positions(interp.indptr, group)
            if not np.array_equal(refit.indices, interp.indices[positions]):
                raise RuntimeError("refitted rows found other neighbours")
            N[positions], dN[:, positions] = refit.N, refit.dN
            condition[group], reproduction[group] = refit.condition, refit.reproduction_error
            weights[positions] = laplacian_weights(particles.x[group], points, refit,
                                                   kernel.laplacian)
    return interp, weights, gamma
