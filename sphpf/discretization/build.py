"""From a config to the particle discretization every particle scene shares: the domain
particles, the zero-flux ghosts with their value map, the interpolants of the kernel family
over both, the Laplacian weights (with oscillating near-flat RBF rows refitted), and the flat
operator arrays the solvers step on.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from sphpf.approx import Interpolants
from sphpf.boundary.maps import GhostMap
from sphpf.discretization.components import build_domain, ghost_map, interpolants, particle_set
from sphpf.discretization.refit import refit_oscillating_rows
from sphpf.geometry.domain import Domain
from sphpf.operators import ParticleOperators, laplacian_weights
from sphpf.particles import ParticleSet

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Discretization:
    domain: Domain
    particles: ParticleSet
    ghosts: GhostMap
    interp: Interpolants
    ops: ParticleOperators
    gamma: np.ndarray | None  # each row's RBF gamma (refit_oscillating_rows); None: no gamma

    def refit_attrs(self, configured_gamma: float) -> dict:
        """Result attributes: how many rows were refitted (and at which gamma)."""
        if self.gamma is None:
            return {}
        refitted = self.gamma != configured_gamma
        levels = "; ".join(f"{int(np.sum(self.gamma == g))} at gamma {g:g}"
                           for g in np.unique(self.gamma[refitted]))
        return {"refitted_rows": int(refitted.sum()), "refitted_gamma": levels or "none"}


def discretize(config, spacing: float | None = None) -> Discretization:
    """Everything the particle solver needs, from the config's geometry, particles,
    boundary and kernel (``spacing``: the scene's default particle spacing)."""
    domain = build_domain(config)
    particles = particle_set(config, domain, spacing)
    ghosts = ghost_map(config, particles)
    interp = interpolants(config, particles, ghosts)
    points = np.vstack([particles.x, ghosts.x])
    weights = laplacian_weights(particles.x, points, interp, config.kernel.laplacian)
    g = sp.csr_matrix(ghosts.matrix)
    interp, weights, gamma = refit_oscillating_rows(config, particles, ghosts, interp, weights, g)
    ops = ParticleOperators(
        len(particles), interp.indptr, interp.indices, np.ascontiguousarray(interp.dN[0]),
        np.ascontiguousarray(interp.dN[1]), weights, g.indptr.astype(np.int64),
        g.indices.astype(np.int64), np.ascontiguousarray(g.data, dtype=np.float64))
    disc = Discretization(domain, particles, ghosts, interp, ops, gamma)
    refits = disc.refit_attrs(config.kernel.gamma)
    if refits.get("refitted_rows"):
        log.info("kernel.max_spread = %g: %d of %d rows refitted (%s)",
                 config.kernel.max_spread, refits["refitted_rows"], len(particles),
                 refits["refitted_gamma"])
    return disc
