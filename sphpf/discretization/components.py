"""Each component of a particle discretization from its config keys: the domain
(``geometry.*``), the domain particles (``particles.*``), the zero-flux ghosts with their value
map (``boundary.*``) and the kernel family's interpolants (``kernel.*``). A bad parameter fails
naming its config key.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from sphpf import ConfigError
from sphpf.approx import Interpolants, build_interpolants
from sphpf.boundary import ghosts as ghost_placement
from sphpf.boundary import maps, walls
from sphpf.budget import bytes_per_particle
from sphpf.config import GEOMETRY_SCHEMAS, Config, check_particle_count, fail, keyed
from sphpf.geometry import GEOMETRIES
from sphpf.geometry.domain import MIN_ELEMENTS_ACROSS, Domain, check_size
from sphpf.particles import DISTRIBUTIONS, ParticleSet


def geometry_kwargs(config: Config) -> dict:
    """The geometry builder's keyword arguments (every schema key but ``name``, ``mesh_size``)."""
    geometry = config.geometry
    items = dataclasses.asdict(geometry) if dataclasses.is_dataclass(geometry) else dict(geometry)
    return {k: v for k, v in items.items() if k not in ("name", "mesh_size")}


def build_domain(config: Config) -> Domain:
    """The run's :class:`sphpf.geometry.domain.Domain`; a bad parameter fails naming its key."""
    name = getattr(config.geometry, "name", None)
    if name not in GEOMETRIES or name not in GEOMETRY_SCHEMAS:
        fail("geometry", name, f"one of {sorted(GEOMETRY_SCHEMAS)}")
    kwargs = geometry_kwargs(config)
    try:
        return GEOMETRIES[name](**kwargs)
    except ConfigError as err:
        raise keyed(err, {k: f"geometry.{k}" for k in kwargs}) from err


def _check_size(domain: Domain, size: float, key: str) -> None:
    try:
        check_size(domain, size, "size")
    except ConfigError as err:
        raise keyed(err, {"size": key}) from err



# Particles per spacing^2 of area: a lattice has 1, a mesh of equilateral triangles 2/sqrt(3);
# this rounds up and covers the ghosts' layers along the boundary.
PARTICLES_PER_CELL = 1.25


def check_domain(config, spacing: float | None = None,
                 spacing_from: str = "the scene's default") -> Domain:
    """Build the domain (an exact description, no mesh) and refuse a spacing too coarse for
    it or so fine that its particles would not fit in memory, before any particle exists
    (``spacing``: the scene's default for a null ``particles.spacing``, ``spacing_from``:
    what the user sets to change it, named in a refusal of it)."""
    domain = build_domain(config)
    if config.particles.distribution == "mesh" and config.geometry.mesh_size is not None:
        key, size = "geometry.mesh_size", config.geometry.mesh_size
    elif config.particles.spacing is not None:
        key, size = "particles.spacing", config.particles.spacing
    else:
        key, size = f"particles.spacing (null: {spacing_from})", None
    if size is not None:
        _check_size(domain, size, key)
    size = size or spacing or default_spacing(domain)
    try:
        check_particle_count(PARTICLES_PER_CELL * domain.area / size**domain.dim, key, size,
                             bytes_per_particle(config.kernel.h, domain.dim))
    except ConfigError as err:  # the domain's size is as much the user's as the spacing
        measure = "volume" if domain.dim == 3 else "area"
        raise ConfigError(f"{err}, in the domain of geometry={domain.name} ({measure} "
                          f"{domain.area:.3g}: its geometry.* keys)") from err
    return domain


def check_derived_spacing(config, domain: Domain, spacing: float, spacing_from: str) -> None:
    """A null ``particles.spacing``'s value ``spacing`` too coarse for the domain, refused
    naming what it follows (``spacing_from``); a scene calls it after its own keys' checks."""
    if config.particles.spacing is None and not (config.particles.distribution == "mesh" and
                                                 config.geometry.mesh_size is not None):
        _check_size(domain, spacing, f"particles.spacing (null: {spacing_from})")


DEFAULT_SPACINGS_ACROSS = 30  # default spacing: the bounding box's largest side / 30


def default_spacing(domain: Domain) -> float:
    """The bounding box's largest side / 30, finer where the domain's features need it."""
    extent = float(np.max(domain.bbox[1] - domain.bbox[0]))
    return min(extent / DEFAULT_SPACINGS_ACROSS, domain.feature_size / (MIN_ELEMENTS_ACROSS + 1))


def used_spacing(config, domain: Domain, spacing: float | None = None) -> float:
    """The spacing :func:`particle_set` builds with: ``geometry.mesh_size`` for mesh
    particles when set, else ``particles.spacing``, else ``spacing``, else the default."""
    if config.particles.distribution == "mesh" and config.geometry.mesh_size is not None:
        return config.geometry.mesh_size
    return config.particles.spacing or spacing or default_spacing(domain)


def particle_set(config, domain: Domain, spacing: float | None = None) -> ParticleSet:
    """The run's domain particles (``particles=``); a bad parameter fails naming its key.

    ``spacing`` is the scene's default for a null ``particles.spacing`` (else
    :func:`default_spacing`).
    """
    particles = config.particles
    spacing = used_spacing(config, domain, spacing)
    name, kwargs, keys = particles.distribution, {}, {"spacing": "particles.spacing"}
    if name == "mesh":
        if config.geometry.mesh_size is not None:
            keys = {"spacing": "geometry.mesh_size"}
        keys["mesh_size"] = keys["spacing"]
        keys["structured"] = "particles.structured"
        kwargs = {"structured": particles.structured}
    elif name == "random" or particles.jitter:  # a jittered lattice is a random distribution
        name = "random"
        kwargs = {"seed": particles.seed, "jitter": particles.jitter, "relax": particles.relax}
        keys.update(seed="particles.seed", jitter="particles.jitter", relax="particles.relax")
    try:
        return DISTRIBUTIONS[name](domain, spacing, **kwargs)
    except ConfigError as err:
        raise keyed(err, keys) from err


def ghost_map(config, particles: ParticleSet, domain: Domain | None = None) -> maps.GhostMap:
    """The zero-flux ghosts of ``boundary.ghosts`` with their value map G (in 3D from the
    ``domain``'s exact walls, :mod:`sphpf.boundary.walls`)."""
    options = config.boundary
    if particles.dim == 3:
        return _wall_ghost_map(config, particles, domain)
    if options.ghosts == "parent":
        delta2 = ghost_placement.mean_neighbour_distance(particles) if options.delta2 is None \
            else options.delta2 * particles.spacing
        ghosts = ghost_placement.ghost_particles(particles, signed=options.signed, delta2=delta2)
        return maps.parent_map(particles, ghosts)
    ghosts = ghost_placement.ghost_particles(particles, signed=options.signed)
    if options.ghosts == "image":
        return maps.image_map(particles, ghosts, config.kernel.h * particles.spacing,
                                  corners=options.corners)
    return maps.mirror_map(particles, ghosts, config.kernel.h * particles.spacing,
                               h=options.mirror_h, corners=options.corners)


def _wall_ghost_map(config, particles: ParticleSet, domain: Domain) -> maps.GhostMap:
    options, support = config.boundary, config.kernel.h * particles.spacing
    if not options.signed:
        fail("boundary.signed", options.signed, "true only in 3D (a 3D domain's wall normals "
             "are exact; the unsigned distance of Fig. 5 is a 2D study)")
    if options.ghosts == "parent":
        delta2 = ghost_placement.mean_neighbour_distance(particles) if options.delta2 is None \
            else options.delta2 * particles.spacing
        return maps.parent_map(particles, walls.wall_ghosts(particles, domain, delta2))
    ghosts = walls.wall_ghosts(particles, domain)
    if options.ghosts == "image":
        return walls.wall_image_map(particles, domain, ghosts, support, corners=options.corners)
    return walls.wall_mirror_map(particles, domain, ghosts, support, h=options.mirror_h,
                                 corners=options.corners)


def interpolants(config, particles: ParticleSet, ghosts: maps.GhostMap,
                 rows: np.ndarray | None = None, gamma: float | None = None) -> Interpolants:
    """The kernel family's interpolants at the domain particles (or those of ``rows``) over
    domain and ghosts, with the configured gamma or ``gamma``."""
    kernel = config.kernel
    points = np.vstack([particles.x, ghosts.x])
    volume = np.concatenate([particles.volume, particles.volume[ghosts.parent]])
    centers = particles.x if rows is None else particles.x[rows]
    return build_interpolants(
        kernel.family, centers, points, kernel.h * particles.spacing, volume=volume,
        gamma=kernel.gamma if gamma is None else gamma, degree=kernel.degree, power=kernel.power,
        max_condition=kernel.max_condition, max_reproduction_error=kernel.max_reproduction_error,
    )


