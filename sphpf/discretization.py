"""From a config to the particle discretization every particle scene shares: the domain
particles (``particles=``), the zero-flux ghosts with their value map (``boundary.*``), the
interpolants of the kernel family over both, and the Laplacian weights (``kernel.*``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from . import ConfigError, boundary
from .approx import Interpolants, build_interpolants
from .config import build_domain, keyed
from .geometry import MIN_ELEMENTS_ACROSS, Domain
from .operators import laplacian_weights
from .particles import DISTRIBUTIONS, ParticleSet
from .solvers.sph_pfm import ParticleOperators

DEFAULT_SPACINGS_ACROSS = 30  # default spacing: the bounding box's largest side / 30


def default_spacing(domain: Domain) -> float:
    """The bounding box's largest side / 30, finer where the domain's features need it."""
    extent = float(np.max(domain.bbox[1] - domain.bbox[0]))
    return min(extent / DEFAULT_SPACINGS_ACROSS, domain.feature_size / (MIN_ELEMENTS_ACROSS + 1))


def particle_set(config, domain: Domain) -> ParticleSet:
    """The run's domain particles (``particles=``); a bad parameter fails naming its key."""
    particles = config.particles
    spacing = particles.spacing or default_spacing(domain)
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


def interpolants(config, particles: ParticleSet, ghosts: boundary.GhostMap) -> Interpolants:
    """The kernel family's interpolants at the domain particles over domain and ghosts."""
    kernel = config.kernel
    points = np.vstack([particles.x, ghosts.x])
    volume = np.concatenate([particles.volume, particles.volume[ghosts.parent]])
    return build_interpolants(
        kernel.family, particles.x, points, kernel.h * particles.spacing, volume=volume,
        gamma=kernel.gamma, degree=kernel.degree, max_condition=kernel.max_condition,
        max_reproduction_error=kernel.max_reproduction_error,
    )


@dataclass(frozen=True)
class Discretization:
    domain: Domain
    particles: ParticleSet
    ghosts: boundary.GhostMap
    interp: Interpolants
    ops: ParticleOperators


def discretize(config) -> Discretization:
    """Everything the particle solver needs, from the config's geometry, particles,
    boundary and kernel."""
    domain = build_domain(config)
    particles = particle_set(config, domain)
    ghosts = ghost_map(config, particles)
    interp = interpolants(config, particles, ghosts)
    points = np.vstack([particles.x, ghosts.x])
    weights = laplacian_weights(particles.x, points, interp, config.kernel.laplacian)
    g = sp.csr_matrix(ghosts.matrix)
    ops = ParticleOperators(
        len(particles), interp.indptr, interp.indices, np.ascontiguousarray(interp.dN[0]),
        np.ascontiguousarray(interp.dN[1]), weights, g.indptr.astype(np.int64),
        g.indices.astype(np.int64), np.ascontiguousarray(g.data, dtype=np.float64))
    return Discretization(domain, particles, ghosts, interp, ops)
