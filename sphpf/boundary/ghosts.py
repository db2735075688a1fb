"""Ghost placement: one ghost per boundary particle along its outward normal (Eq. 89), and
the bookkeeping of a particle set with its ghosts appended (each ghost knows its parent).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from scipy.spatial import cKDTree

from sphpf import ConfigError
from sphpf.boundary.distance import (
    FIT_RADIUS_CELLS,
    distance_gradient,
    normal_lines,
    orient_outward,
    signed_distance,
    unsigned_distance,
)
from sphpf.particles import DOMAIN, GHOST, ParticleSet


@dataclass(frozen=True, eq=False)
class Ghosts:
    """One zero-flux ghost per boundary particle.

    Attributes
    ----------
    x : (g, d) float64
        Ghost positions ``x_B + delta_2 n`` (Eq. 89).
    parent : (g,) int64
        Index of each ghost's boundary particle in the particle set it was built from.
    normal : (g, d) float64
        Outward unit normal at the parent.
    """

    x: np.ndarray
    parent: np.ndarray
    normal: np.ndarray


def ghost_particles(
    particles: ParticleSet,
    signed: bool = True,
    delta1: float | None = None,
    delta2: float | np.ndarray | None = None,
    cell_size: float | None = None,
    band: int = 3,
) -> Ghosts:
    """One zero-flux ghost per boundary particle, along the outward normal (Eqs. 84-89).

    Parameters
    ----------
    particles : ParticleSet
        Domain particles; those with ``is_boundary`` are the ``x_B``.
    signed : bool
        True: sign the distance with the probes (Eqs. 86-88) and take the normal from its
        gradient. False: the unsigned distance's normal line oriented away from the
        boundary particles' centroid (reproduces the paper's Fig. 5 failure at cavities).
    delta1 : float or None
        Probe distance ``delta_1`` (Eqs. 87-88); None for half the spacing.
    delta2 : float, (b,) array or None
        Ghost distance ``delta_2`` (Eq. 89), per boundary particle or one for all; None for
        the particle spacing. :func:`mean_neighbour_distance` gives the paper's choice.
    cell_size : float or None
        Background grid cell size; None for the particle spacing.
    band : int
        Band of cells around the boundary-embedded cells (>= ``FIT_RADIUS_CELLS``).

    Returns
    -------
    Ghosts
        In the order of the boundary particles in ``particles``.
    """
    is_domain = particles.kind == DOMAIN
    boundary_index = np.flatnonzero(particles.is_boundary & is_domain)
    if len(boundary_index) == 0:
        raise ConfigError("particles: no boundary particles to build ghosts from")
    if band < FIT_RADIUS_CELLS:
        raise ConfigError(f"band={band} must be at least {FIT_RADIUS_CELLS} cells")
    spacing = particles.spacing
    delta1 = 0.5 * spacing if delta1 is None else delta1
    delta2 = spacing if delta2 is None else delta2
    cell_size = spacing if cell_size is None else cell_size
    if not delta1 > 0:
        raise ConfigError(f"delta1 must be > 0, got {delta1}")
    if not np.all(np.asarray(delta2) > 0):
        raise ConfigError("delta2 must be > 0")
    boundary_x = particles.x[boundary_index]
    grid = unsigned_distance(boundary_x, cell_size, band)
    lines = normal_lines(boundary_x, grid)
    if signed:
        interior_x = particles.x[is_domain & ~particles.is_boundary]
        lines = orient_outward(boundary_x, lines, interior_x)
        gradient = distance_gradient(boundary_x, signed_distance(boundary_x, grid, lines, delta1))
        length = np.linalg.norm(gradient, axis=1, keepdims=True)
        # A vanishing fitted gradient (not seen in practice) falls back to the probe line.
        normal = np.where(length > 1e-6, gradient / np.maximum(length, 1e-300), lines)
    else:
        centroid = boundary_x.mean(axis=0)
        flip = np.sum((boundary_x - centroid) * lines, axis=1) < 0
        normal = np.where(flip[:, None], -lines, lines)
    delta2 = np.broadcast_to(np.asarray(delta2, dtype=np.float64), (len(boundary_index),))
    return Ghosts(x=boundary_x + delta2[:, None] * normal, parent=boundary_index, normal=normal)


def mean_neighbour_distance(particles: ParticleSet, count: int | None = None) -> np.ndarray:
    """Mean distance from each boundary particle to its nearest domain particles.

    The paper's ``delta_2`` (Eq. 89): "the average Euclidean distance between the particles
    present in the kernel", here over the ``count`` nearest (default ``2 * d``).

    Parameters
    ----------
    particles : ParticleSet
    count : int or None

    Returns
    -------
    (b,) float64
        In the order of the boundary particles.
    """
    is_domain = particles.kind == DOMAIN
    count = 2 * particles.dim if count is None else count
    boundary_x = particles.x[particles.is_boundary & is_domain]
    distance, _ = cKDTree(particles.x[is_domain]).query(boundary_x, k=count + 1)
    return distance[:, 1:].mean(axis=1)  # the first is the particle itself


def append_ghosts(particles: ParticleSet, ghosts: Ghosts) -> ParticleSet:
    """The particle set with the ghosts appended (kind GHOST, parent set, parent's volume).

    Parameters
    ----------
    particles : ParticleSet
    ghosts : Ghosts
        Built from ``particles``.

    Returns
    -------
    ParticleSet
        The original particles keep their indices; the ghosts follow them.
    """
    count = len(ghosts.x)
    return ParticleSet(
        x=np.vstack([particles.x, ghosts.x]),
        volume=np.concatenate([particles.volume, particles.volume[ghosts.parent]]),
        kind=np.concatenate([particles.kind, np.full(count, GHOST, dtype=np.int8)]),
        parent=np.concatenate([particles.parent, ghosts.parent]),
        is_boundary=np.concatenate([particles.is_boundary, np.zeros(count, dtype=bool)]),
        spacing=particles.spacing,
        mesh=particles.mesh,
    )


def ghost_pairs(particles: ParticleSet) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the ghosts and of their parents, for :func:`copy_parents`."""
    ghost_index = np.flatnonzero(particles.kind == GHOST)
    return ghost_index, particles.parent[ghost_index]


@numba.njit(cache=True)
def copy_parents(field: np.ndarray, ghost_index: np.ndarray, parent_index: np.ndarray) -> None:
    """Give each ghost its parent's value, in place: ``f(x_v) = f(x_B)`` (Eq. 90)."""
    for k in range(ghost_index.shape[0]):
        field[ghost_index[k]] = field[parent_index[k]]
