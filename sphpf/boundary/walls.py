"""Zero-flux ghosts of a 3D domain from its exact walls (``sphpf.geometry.solids``).

A 3D domain knows its boundary exactly (face planes, spheres), so its ghosts need none of
the 2D construction from the boundary particles (the distance grid of
:mod:`sphpf.boundary.distance`): each boundary particle lies on one wall (a face, the
sphere), two (a box edge) or three (a box corner), found from the walls' signed distances,
and its outward normal is the normalised sum of theirs. The three ghost kinds of
``boundary.ghosts`` are then:

- ``parent``: one ghost at ``x_B + delta_2 n`` with its parent's value (Eqs. 89-90).
- ``mirror``: for a particle on walls with normals ``n_w``, ghosts at
  ``x_B + s sum_w i_w n_w`` (``i_w >= 0``, not all zero, within the support radius), each
  valued by interpolation at its mirror point ``x_B - s sum_w i_w n_w``. On one wall these
  are the layers along the normal of :func:`sphpf.boundary.maps.mirror_map`; at an edge or
  a corner of a box they fill the quarter (eighth) space outside it with the point images
  through the edge (corner), which is the even extension across both (all three) planes:
  exact for a zero-flux field, as the 2D corner fill is. A mirror point that is a domain
  particle (a lattice on a box: all of them) takes that particle's value, not the
  interpolant's there (:func:`mirror_rows`).
- ``image``: each domain particle within the support radius of a wall reflected across it
  (a plane; for a sphere, its tangent plane at the foot), and across every pair and triple
  of box planes it is near (the edge and corner images), carrying the source's value.
"""

from __future__ import annotations

from itertools import combinations, product

import numpy as np
from scipy.sparse import csr_matrix
from scipy.spatial import cKDTree

from sphpf.boundary.ghosts import Ghosts
from sphpf.boundary.maps import MIN_MIRROR_NEIGHBOURS, GhostMap, interpolation_rows, own_side
from sphpf.geometry.domain import Domain
from sphpf.particles import DOMAIN, ParticleSet

# A boundary particle within this fraction of a spacing of a wall's surface lies on it.
ON_WALL = 1e-6
# A mirror point within this fraction of a spacing of a domain particle is that particle.
COINCIDENT = 1e-9
# A quadratic MLS basis has 10 terms in 3D (6 in 2D): twice the 2D minimum of neighbours.
MIN_NEIGHBOURS_3D = 2 * MIN_MIRROR_NEIGHBOURS


def walls_of(domain: Domain, x: np.ndarray, spacing: float) -> np.ndarray:
    """``(n, w)`` bool: which of the domain's walls each point lies on."""
    return np.stack([np.abs(w.distance(x)) <= ON_WALL * spacing for w in domain.walls], axis=1)


def wall_ghosts(particles: ParticleSet, domain: Domain,
                delta2: float | np.ndarray | None = None) -> Ghosts:
    """One ghost per boundary particle along its exact outward normal (Eq. 89 with the
    normal of the walls it lies on; their normalised sum on an edge or a corner)."""
    parent = np.flatnonzero(particles.is_boundary & (particles.kind == DOMAIN))
    boundary_x = particles.x[parent]
    on = walls_of(domain, boundary_x, particles.spacing)
    normal = np.zeros_like(boundary_x)
    for k, wall in enumerate(domain.walls):
        normal[on[:, k]] += wall.normal(boundary_x[on[:, k]])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    delta2 = particles.spacing if delta2 is None else delta2
    delta2 = np.broadcast_to(np.asarray(delta2, dtype=np.float64), (len(parent),))
    return Ghosts(x=boundary_x + delta2[:, None] * normal, parent=parent, normal=normal)


def wall_mirror_map(particles: ParticleSet, domain: Domain, ghosts: Ghosts, support: float, *,
                    family: str = "mls_s4", h: float = 2.5, corners: bool = True) -> GhostMap:
    """Mirrored ghosts of a 3D domain (module docstring), valued by ``family`` with support
    ``h`` spacings at their mirror points; ``corners=False`` gives an edge or corner
    particle only the layers along its summed normal."""
    spacing = particles.spacing
    layers = max(1, int(np.floor(support / spacing * (1.0 + 1e-9))))
    boundary_x = particles.x[ghosts.parent]
    on = walls_of(domain, boundary_x, spacing)
    offsets, owner, layer = [], [], []
    for b in range(len(boundary_x)):
        normals = [wall.normal(boundary_x[b:b + 1])[0] for k, wall in enumerate(domain.walls)
                   if on[b, k]]
        if len(normals) == 1 or not corners:
            steps = np.arange(1, layers + 1, dtype=np.float64)[:, None] * ghosts.normal[b]
        else:
            index = np.array([i for i in product(range(layers + 1), repeat=len(normals))
                              if any(i)], dtype=np.float64)
            steps = index @ np.array(normals)
        steps = spacing * steps[np.linalg.norm(steps, axis=1) * spacing <= support * (1 + 1e-9)]
        offsets.append(steps)
        owner.append(np.full(len(steps), b, dtype=np.int64))
        layer.append(np.rint(np.linalg.norm(steps, axis=1) / spacing).astype(np.int64)
                     if len(normals) == 1 or not corners else np.zeros(len(steps), np.int64))
    offsets, owner, layer = np.vstack(offsets), np.concatenate(owner), np.concatenate(layer)
    origin = boundary_x[owner]
    keep = own_side(origin + offsets, np.linalg.norm(offsets, axis=1), boundary_x)
    offsets, owner, layer, origin = offsets[keep], owner[keep], layer[keep], origin[keep]
    domain_index = np.flatnonzero(particles.kind == DOMAIN)
    matrix = mirror_rows(origin - offsets, particles, domain_index, family, h * spacing)
    return GhostMap(origin + offsets, ghosts.parent[owner], ghosts.normal[owner], layer, matrix)


def mirror_rows(mirror: np.ndarray, particles: ParticleSet, domain_index: np.ndarray,
                family: str, radius: float) -> csr_matrix:
    """The ghosts' values from their mirror points: a domain particle's own value where one
    sits at the mirror point (within ``COINCIDENT`` spacings), else interpolated there.

    Why: on a box's lattice every mirror point is a lattice particle, and an MLS row there
    is not that particle's value (MLS approximates, it does not interpolate), so the ghosts
    were the even extension only to the interpolant's error, and the folded operators lost
    the mirror symmetry that makes them conservative in the lattice's trapezoid volumes
    (``V^T L = 0``, :func:`sphpf.particles._area_weights`). With the particle's own value
    the extension is exact."""
    distance, nearest = cKDTree(particles.x[domain_index]).query(mirror)
    exact = distance <= COINCIDENT * particles.spacing
    shape = (len(mirror), len(particles))
    on_particle = csr_matrix((np.ones(int(exact.sum())),
                              (np.flatnonzero(exact), domain_index[nearest[exact]])), shape=shape)
    between = np.flatnonzero(~exact)
    if not len(between):
        return on_particle
    interpolated = interpolation_rows(mirror[between], particles, domain_index, family, radius,
                                      min_neighbours=MIN_NEIGHBOURS_3D).tocoo()
    return on_particle + csr_matrix((interpolated.data,
                                     (between[interpolated.row], interpolated.col)),
                                    shape=shape)


def wall_image_map(particles: ParticleSet, domain: Domain, ghosts: Ghosts, support: float, *,
                   corners: bool = True) -> GhostMap:
    """Image ghosts of a 3D domain (module docstring): the near-wall domain particles
    reflected across each wall within ``support``, and with ``corners`` across each pair and
    triple of planes they are near; images that land inside the domain are dropped."""
    source = np.flatnonzero((particles.kind == DOMAIN) & ~particles.is_boundary)
    x = particles.x[source]
    depth = np.stack([-w.distance(x) for w in domain.walls], axis=1)  # > 0 inside
    near = (depth > 0) & (depth <= support * (1 + 1e-9))
    planes = [k for k, w in enumerate(domain.walls) if w.kind == "plane"]
    subsets = [(k,) for k in range(len(domain.walls))]
    if corners:
        subsets += [s for size in (2, 3) for s in combinations(planes, size)]
    images, sources, normals = [], [], []
    for subset in subsets:
        rows = np.flatnonzero(near[:, list(subset)].all(axis=1))
        image, normal = x[rows].copy(), np.zeros((len(rows), 3))
        for k in subset:  # successive reflections: across orthogonal planes they commute
            n = domain.walls[k].normal(image)
            image += 2.0 * (-domain.walls[k].distance(image))[:, None] * n
            normal += n
        images.append(image)
        sources.append(source[rows])
        normals.append(normal / np.linalg.norm(normal, axis=1, keepdims=True))
    images, sources, normals = np.vstack(images), np.concatenate(sources), np.vstack(normals)
    boundary_x = particles.x[ghosts.parent]
    half_way = 0.5 * np.linalg.norm(images - particles.x[sources], axis=1)
    keep = (domain.signed_distance(images) > 0) & own_side(images, half_way, boundary_x)
    images, sources, normals, half_way = images[keep], sources[keep], normals[keep], \
        half_way[keep]
    _, nearest = cKDTree(boundary_x).query(images)
    count = len(images)
    matrix = csr_matrix((np.ones(count), (np.arange(count), sources)),
                        shape=(count, len(particles)))
    layer = np.ceil(half_way / particles.spacing - 1e-9).astype(np.int64)
    return GhostMap(images, ghosts.parent[nearest], normals, layer, matrix)
