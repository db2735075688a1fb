"""From a config to the particle discretization every particle scene shares: the domain
particles, the zero-flux ghosts with their value map, the interpolants of the kernel family
over both, the Laplacian weights (with oscillating near-flat RBF rows refitted), and the flat
operator arrays the solvers step on.
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from sphpf import ConfigError
from sphpf.approx import Interpolants
from sphpf.boundary.maps import GhostMap
from sphpf.discretization import cache, moments3d
from sphpf.discretization.components import (
    build_domain,
    ghost_map,
    interpolants,
    particle_set,
    used_spacing,
)
from sphpf.discretization.refit import refit_oscillating_rows
from sphpf.geometry.domain import Domain
from sphpf.operators import ParticleOperators, laplacian_weights
from sphpf.particles import ParticleSet
from sphpf.stability import StabilityReport, forward_euler_report

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Discretization:
    domain: Domain
    particles: ParticleSet
    ghosts: GhostMap
    interp: Interpolants
    ops: ParticleOperators
    gamma: np.ndarray | None  # each row's RBF gamma (refit_oscillating_rows); None: no gamma
    cache_key: str = ""  # cache.cache_key of this discretization
    cache_status: str = "off"  # "hit", "miss" or "off" (cache.enabled = false)
    cache_path: Path | None = None

    def refit_attrs(self, configured_gamma: float) -> dict:
        """Result attributes: how many rows were refitted (and at which gamma), and whether
        the discretization came from the cache (``discretization_cache``: hit, miss, off)."""
        attrs = {"discretization_cache": self.cache_status,
                 "discretization_key": self.cache_key}
        if self.gamma is None:
            return attrs
        refitted = self.gamma != configured_gamma
        levels = "; ".join(f"{int(np.sum(self.gamma == g))} at gamma {g:g}"
                           for g in np.unique(self.gamma[refitted]))
        return {**attrs, "refitted_rows": int(refitted.sum()),
                "refitted_gamma": levels or "none"}

    def spectrum(self, horizon: float | None = None) -> StabilityReport:
        """The forward-Euler report of the folded unit Laplacian (the step bounds' input),
        its growth screen resolved for ``horizon`` (:func:`sphpf.stability.forward_euler_report`),
        from the cache when this discretization has an entry there that is as fine."""
        report = cache.load_spectrum(self.cache_path) if self.cache_path else None
        if report is not None and not report.resolves(horizon):
            log.info("the cached spectrum's growth screen (%.3g) is coarser than this run "
                     "needs: checked again", report.resolution)
            report = None
        if report is None:
            report = forward_euler_report(self.ops.folded_laplacian(), horizon=horizon)
            if self.cache_path is not None:
                cache.store_spectrum(self.cache_path, report)
        else:
            log.info("spectrum from the discretization cache (%s)", self.cache_key)
        return report


def moment_corrected(kind: str, particles: ParticleSet, points: np.ndarray,
                     interp: Interpolants, weights: np.ndarray):
    """The interpolants' gradient rows and the Laplacian weights made exact on the moment
    conditions of ``kind`` (:func:`sphpf.discretization.moments3d.corrected`), 3D lattice
    particles only."""
    if particles.dim != 3:
        raise ConfigError(f"solver.stencil = {kind!r} is not allowed: plain in 2D (the "
                          "moment-corrected stencils are the 3D lattice particles'; the 2D "
                          "band's is narrow_band.stencil)")
    offsets = moments3d.lattice_offsets(particles.x, points, interp.indptr, interp.indices,
                                        particles.spacing)
    dN, weights = moments3d.corrected(kind, offsets, interp.indptr, interp.dN, weights,
                                      particles.spacing)
    return dataclasses.replace(interp, dN=dN), weights


def discretize(config, spacing: float | None = None, stencil: str = "plain") -> Discretization:
    """Everything the particle solver needs, from the config's geometry, particles,
    boundary and kernel (``spacing``: the scene's default particle spacing; ``stencil``: one
    of :data:`sphpf.discretization.moments3d.STENCILS`, the caller's resolved
    ``solver.stencil``: plain keeps the kernel's weights).

    With ``cache.enabled`` the result is looked up under ``cache.dir`` by
    :func:`sphpf.discretization.cache.cache_key` and stored there after a build."""
    domain = build_domain(config)
    options = getattr(config, "cache", None)
    path, key, stored = None, "", None
    if options is not None and options.enabled:
        if not isinstance(options.dir, str) or not options.dir:
            raise ConfigError(f"cache.dir = {options.dir!r} is not allowed: a directory path")
    if options is not None and options.enabled and cache.writable(options.dir):
        key = cache.cache_key(config, used_spacing(config, domain, spacing), stencil)
        path = Path(options.dir) / f"{key}.npz"
        stored = cache.load(path, key)
    if stored is not None:
        particles, ghosts, interp, weights, gamma = stored
        log.info("discretization from the cache: %s", path)
    else:
        particles = particle_set(config, domain, spacing)
        ghosts = ghost_map(config, particles, domain)
        interp = interpolants(config, particles, ghosts)
        points = np.vstack([particles.x, ghosts.x])
        weights = laplacian_weights(particles.x, points, interp, config.kernel.laplacian)
        interp, weights, gamma = refit_oscillating_rows(config, particles, ghosts, interp,
                                                        weights, sp.csr_matrix(ghosts.matrix))
        if stencil != "plain":
            interp, weights = moment_corrected(stencil, particles, points, interp, weights)
        if path is not None:
            cache.store(path, key, particles, ghosts, interp, weights, gamma)
    g = sp.csr_matrix(ghosts.matrix)
    ops = ParticleOperators(
        len(particles), interp.indptr, interp.indices, np.ascontiguousarray(interp.dN[0]),
        np.ascontiguousarray(interp.dN[1]), weights, g.indptr.astype(np.int64),
        g.indices.astype(np.int64), np.ascontiguousarray(g.data, dtype=np.float64),
        np.ascontiguousarray(interp.dN[2]) if particles.dim == 3 else None)
    status = "off" if path is None else ("hit" if stored is not None else "miss")
    disc = Discretization(domain, particles, ghosts, interp, ops, gamma, key, status, path)
    refits = disc.refit_attrs(config.kernel.gamma)
    if refits.get("refitted_rows"):
        log.info("kernel.max_spread = %g: %d of %d rows refitted (%s)",
                 config.kernel.max_spread, refits["refitted_rows"], len(particles),
                 refits["refitted_gamma"])
    return disc
