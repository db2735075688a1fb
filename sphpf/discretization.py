"""From a config to the particle discretization every particle scene shares: the domain
particles (``particles=``), the zero-flux ghosts with their value map (``boundary.*``), the
interpolants of the kernel family over both, and the Laplacian weights (``kernel.*``).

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

import logging
from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp

from . import ConfigError, boundary
from .approx import FAMILIES, Interpolants, build_interpolants
from .config import build_domain, keyed
from .geometry import MIN_ELEMENTS_ACROSS, Domain
from .operators import folded_laplacian, laplacian_weights, row_spread
from .particles import DISTRIBUTIONS, ParticleSet
from .solvers.sph_pfm import ParticleOperators

log = logging.getLogger(__name__)

DEFAULT_SPACINGS_ACROSS = 30  # default spacing: the bounding box's largest side / 30


def default_spacing(domain: Domain) -> float:
    """The bounding box's largest side / 30, finer where the domain's features need it."""
    extent = float(np.max(domain.bbox[1] - domain.bbox[0]))
    return min(extent / DEFAULT_SPACINGS_ACROSS, domain.feature_size / (MIN_ELEMENTS_ACROSS + 1))


def particle_set(config, domain: Domain, spacing: float | None = None) -> ParticleSet:
    """The run's domain particles (``particles=``); a bad parameter fails naming its key.

    ``spacing`` is the scene's default for a null ``particles.spacing`` (else
    :func:`default_spacing`).
    """
    particles = config.particles
    spacing = particles.spacing or spacing or default_spacing(domain)
    name, kwargs, keys = particles.distribution, {}, {"spacing": "particles.spacing"}
    if name == "mesh":
        if config.geometry.mesh_size is not None:
            spacing = config.geometry.mesh_size
            keys = {"spacing": "geometry.mesh_size"}
        keys["mesh_size"] = keys["spacing"]
        keys["structured"] = "particles.structured"
        kwargs = {"structured": particles.structured}
    elif name == "random" or particles.jitter:  # a jittered lattice is a random distribution
        name = "random"
        kwargs = {"seed": particles.seed, "jitter": particles.jitter}
        keys.update(seed="particles.seed", jitter="particles.jitter")
    try:
        return DISTRIBUTIONS[name](domain, spacing, **kwargs)
    except ConfigError as err:
        raise keyed(err, keys) from err


def ghost_map(config, particles: ParticleSet) -> boundary.GhostMap:
    """The zero-flux ghosts of ``boundary.ghosts`` with their value map G."""
    options = config.boundary
    if options.ghosts == "parent":
        delta2 = boundary.mean_neighbour_distance(particles) if options.delta2 is None \
            else options.delta2 * particles.spacing
        ghosts = boundary.ghost_particles(particles, signed=options.signed, delta2=delta2)
        return boundary.parent_map(particles, ghosts)
    ghosts = boundary.ghost_particles(particles, signed=options.signed)
    if options.ghosts == "image":
        return boundary.image_map(particles, ghosts, config.kernel.h * particles.spacing,
                                  corners=options.corners)
    return boundary.mirror_map(particles, ghosts, config.kernel.h * particles.spacing,
                               h=options.mirror_h, corners=options.corners)


def interpolants(config, particles: ParticleSet, ghosts: boundary.GhostMap,
                 rows: np.ndarray | None = None, gamma: float | None = None) -> Interpolants:
    """The kernel family's interpolants at the domain particles (or those of ``rows``) over
    domain and ghosts, with the configured gamma or ``gamma``."""
    kernel = config.kernel
    points = np.vstack([particles.x, ghosts.x])
    volume = np.concatenate([particles.volume, particles.volume[ghosts.parent]])
    centers = particles.x if rows is None else particles.x[rows]
    return build_interpolants(
        kernel.family, centers, points, kernel.h * particles.spacing, volume=volume,
        gamma=kernel.gamma if gamma is None else gamma, degree=kernel.degree,
        max_condition=kernel.max_condition, max_reproduction_error=kernel.max_reproduction_error,
    )


def _positions(indptr: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """CSR positions of the entries of ``rows``, row after row."""
    counts = indptr[rows + 1] - indptr[rows]
    starts = np.repeat(indptr[rows] - np.r_[0, np.cumsum(counts)[:-1]], counts)
    return starts + np.arange(counts.sum())


def refit_oscillating_rows(config, particles: ParticleSet, ghosts: boundary.GhostMap,
                           interp: Interpolants, weights: np.ndarray,
                           ghost_matrix: sp.csr_matrix):
    """Refit the rows whose Laplacian spread exceeds ``kernel.max_spread`` (module docstring).

    Returns the interpolants, the Laplacian weights and each row's gamma (None for families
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
    N, dN, weights = interp.N.copy(), interp.dN.copy(), weights.copy()
    condition, reproduction = interp.condition.copy(), interp.reproduction_error.copy()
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
    interp = replace(interp, N=N, dN=dN, condition=condition, reproduction_error=reproduction)
    return interp, weights, gamma


@dataclass(frozen=True)
class Discretization:
    domain: Domain
    particles: ParticleSet
    ghosts: boundary.GhostMap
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
