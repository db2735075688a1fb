"""Particle distributions over a domain, and refinement points (Gauss points of the mesh).

Every distribution returns a :class:`ParticleSet`: positions, an area weight (volume), a kind
tag (domain, refinement, ghost), the parent of each ghost, a boundary flag and the nominal
spacing. Distributions register by name in :data:`DISTRIBUTIONS`:

- ``lattice``: a square (cubic in 3D) lattice clipped to the domain.
- ``mesh``: the vertices of a gmsh triangulation (paper Fig. 7b; tetrahedra in 3D).
- ``random``: uniform random points, or a lattice jittered by a fraction of the spacing.

On a curved boundary lattice points miss the curve, so in every distribution the boundary
particles lie on the exact boundary curve about ``spacing`` apart and interior points closer
than ``0.5 * spacing`` to it are dropped: each zero-flux ghost (paper Eq. 89) then has its
parent on the boundary. Particles are ordered along a Morton (Z-order) curve over the
domain's bounding box, boundary particles included, so that neighbours are near in memory.

Refinement particles (paper section 3, Fig. 7c) are the physical Gauss points of the mesh
triangles: :func:`gauss_points` and :func:`refinement_particles`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sphpf import ConfigError, relaxation
from sphpf.geometry import meshing
from sphpf.geometry.domain import Domain, Mesh, check_size, sample_boundary

# Kind tags of ``ParticleSet.kind``.
DOMAIN = 0
REFINEMENT = 1
GHOST = 2

# Interior points closer than this many spacings to the boundary are dropped (the boundary
# particles on the curve stand in for them).
BOUNDARY_CLEARANCE = 0.5

# Bits per axis of the Morton code (up to 3 x 21 bits of key: ~2e6 cells a side).
MORTON_BITS = 21


@dataclass(frozen=True, eq=False)
class ParticleSet:
    """Particles with their area weights and kind tags.

    Attributes
    ----------
    x : (n, d) float64
        Positions.
    volume : (n,) float64
        Area (length in 1D) each particle stands for.
    kind : (n,) int8
        :data:`DOMAIN`, :data:`REFINEMENT` or :data:`GHOST`.
    parent : (n,) int64
        For a ghost, the index of the boundary particle whose value it copies (Eq. 90);
        -1 otherwise.
    is_boundary : (n,) bool
        True for particles on the domain boundary.
    spacing : float
        The nominal particle spacing.
    mesh : Mesh or None
        For mesh-vertex particles, the triangulation with node ``i`` = particle ``i``.
    """

    x: np.ndarray
    volume: np.ndarray
    kind: np.ndarray
    parent: np.ndarray
    is_boundary: np.ndarray
    spacing: float
    mesh: Mesh | None = None

    def __len__(self) -> int:
        return len(self.x)

    @property
    def dim(self) -> int:
        return int(self.x.shape[1])


DISTRIBUTIONS: dict[str, Callable[..., ParticleSet]] = {}


def register(name: str) -> Callable[[Callable[..., ParticleSet]], Callable[..., ParticleSet]]:
    """Register a distribution in :data:`DISTRIBUTIONS` under ``name``."""

    def add(builder: Callable[..., ParticleSet]) -> Callable[..., ParticleSet]:
        DISTRIBUTIONS[name] = builder
        return builder

    return add


# --------------------------------------------------------------------------- distributions


@register("lattice")
def lattice(domain: Domain, spacing: float) -> ParticleSet:
    """A square lattice clipped to the domain, with boundary particles on the curve.

    The lattice starts at the bounding box's lower corner. Volumes add up to the domain's
    area, boundary particles counting half (in 3D: half per box face, :func:`_area_weights`).

    Parameters
    ----------
    domain : Domain
    spacing : float
        Lattice spacing (> 0, at most ``domain.feature_size / 4``).
    """
    check_size(domain, spacing, "spacing")
    interior = _clear_of_boundary(domain, _lattice_points(domain, spacing), spacing)
    boundary = sample_boundary(domain, spacing)
    return _domain_particles(domain, boundary, interior,
                             _area_weights(domain, boundary, len(interior), lattice=True),
                             spacing)


def _area_weights(domain: Domain, boundary: np.ndarray, n_interior: int,
                  lattice: bool = False) -> np.ndarray:
    """Volumes of boundary-then-interior particles that add up to the domain's area.

    A particle on the boundary curve stands for about half a cell (the rest lies outside),
    an interior one for a whole cell; the common cell size is the one that makes the total
    exact, so volume-weighted means and solid fractions carry no bias from the boundary.

    On a 3D ``lattice``, a particle on a face of the bounding box stands for half a cell per
    face it lies on: a quarter on an edge, an eighth at a corner (the trapezoidal rule's
    weights). On the box and the octant these are the weights in which the mirror-ghost
    operators are conservative, ``V^T L = 0`` (their reflected field is periodic with period
    2L, where a wall node appears once and an inside node twice; the ghosts take their
    mirror particle's value, :func:`sphpf.boundary.walls.mirror_rows`), so the heat the
    latent source deposits at a corner seed is the heat the field gains: 3e-15 apart at
    t = 10 on the 3D band, 1.4 % apart with every boundary particle at half a cell and
    interpolated mirror values. 2D keeps half a cell for every boundary particle, corners
    included (its golden runs; its seeds sit at corners only in the quadrant scenes, whose
    heat enters pointwise). Random interior points keep half a cell for every boundary
    particle: the argument needs the lattice, and the octant's relaxed random particles read
    the heat mode's Rayleigh quotient at -0.92 % with it, -1.08 % with the face weights."""
    weight = np.r_[np.full(len(boundary), 0.5), np.ones(n_interior)]
    if lattice and domain.dim == 3 and len(boundary):
        lower, upper = domain.bbox
        tolerance = 1e-9 * float(np.max(upper - lower))
        faces = ((np.abs(boundary - lower) <= tolerance)
                 | (np.abs(boundary - upper) <= tolerance)).sum(axis=1)
        weight[: len(boundary)] = np.where(faces > 0, 0.5 ** faces, 0.5)
    return weight * (domain.area / weight.sum())


@register("mesh")
def mesh_vertices(domain: Domain, spacing: float, structured: bool = False) -> ParticleSet:
    """The vertices of a gmsh triangulation with element size ``spacing`` (paper Fig. 7b).

    Volume is the lumped area: one third of the areas of the triangles around a vertex (half
    the adjacent segment lengths in 1D). The triangulation comes along as ``mesh``,
    renumbered to the particles' order.

    Parameters
    ----------
    domain : Domain
    spacing : float
        Mesh size (> 0, at most ``domain.feature_size / 4``).
    structured : bool
        A transfinite mesh (square only), see :func:`sphpf.geometry.meshing.mesh`.
    """
    check_size(domain, spacing, "spacing")
    triangulation = meshing.mesh(domain, spacing, structured)
    order = morton_order(triangulation.nodes, domain.bbox)
    new_index = np.empty(len(order), dtype=np.int64)
    new_index[order] = np.arange(len(order))
    renumbered = Mesh(
        nodes=triangulation.nodes[order],
        triangles=new_index[triangulation.triangles],
        segments=new_index[triangulation.segments],
        boundary_nodes=np.sort(new_index[triangulation.boundary_nodes]),
        mesh_size=triangulation.mesh_size,
        tetrahedra=new_index[triangulation.tetrahedra],
    )
    n = len(order)
    is_boundary = np.zeros(n, dtype=bool)
    is_boundary[renumbered.boundary_nodes] = True
    return ParticleSet(
        x=renumbered.nodes,
        volume=lumped_volume(renumbered),
        kind=np.full(n, DOMAIN, dtype=np.int8),
        parent=np.full(n, -1, dtype=np.int64),
        is_boundary=is_boundary,
        spacing=float(spacing),
        mesh=renumbered,
    )


@register("random")
def random_points(
    domain: Domain, spacing: float, seed: int = 0, jitter: float | None = None, relax: int = 0
) -> ParticleSet:
    """Random interior points with boundary particles on the curve.

    ``jitter=None``: uniform random interior points, as many as a lattice of this spacing
    would have (``round(area / spacing**d)`` in all, boundary particles included).
    ``jitter=a``: the lattice of :func:`lattice` with each coordinate moved by a uniform
    random amount in ``[-a, a] * spacing``. In both cases interior points closer than half a
    spacing to the boundary are dropped, and the volumes are those of :func:`lattice`
    (a Voronoi-free estimate that adds up to the area).

    Parameters
    ----------
    domain : Domain
    spacing : float
        Nominal spacing (> 0, at most ``domain.feature_size / 4``).
    seed : int
        Seed of the random generator: the same seed gives the same particles.
    jitter : float or None
        Jitter amplitude as a fraction of the spacing, in ``[0, 0.5)``; None for uniform
        random points.
    relax : int
        Iterations of pair repulsion on the interior points (:mod:`sphpf.relaxation`); 0
        keeps them as drawn.
    """
    check_size(domain, spacing, "spacing")
    rng = np.random.default_rng(seed)
    boundary = sample_boundary(domain, spacing)
    if jitter is None:
        wanted = max(int(round(domain.area / spacing**domain.dim)) - len(boundary), 1)
        interior = _uniform_points(domain, spacing, wanted, rng)
    else:
        if not 0 <= jitter < 0.5:
            raise ConfigError(
                f"jitter must be in [0, 0.5) (a fraction of the spacing), got {jitter}"
            )
        candidates = _lattice_points(domain, spacing)
        candidates = candidates + jitter * spacing * rng.uniform(-1.0, 1.0, candidates.shape)
        interior = _clear_of_boundary(domain, candidates, spacing)
    if not (isinstance(relax, int) and relax >= 0):
        raise ConfigError(f"relax must be an integer >= 0 (iterations), got {relax}")
    if relax:
        points = relaxation.relax(np.vstack([boundary, interior]),
                                  np.arange(len(boundary) + len(interior)) >= len(boundary),
                                  domain, spacing, relax, BOUNDARY_CLEARANCE)
        interior = points[len(boundary):]
    return _domain_particles(domain, boundary, interior,
                             _area_weights(domain, boundary, len(interior)), spacing)


# --------------------------------------------------------------------------- mesh quantities


def lumped_volume(mesh: Mesh) -> np.ndarray:
    """Lumped area of each node: a third of each adjacent triangle's area.

    For a 1D mesh, half of each adjacent segment's length; in 3D a quarter of each adjacent
    tetrahedron's volume.

    Parameters
    ----------
    mesh : Mesh

    Returns
    -------
    (n,) float64
        Sums to the area (length) of the mesh.
    """
    cells = {1: mesh.segments, 2: mesh.triangles, 3: mesh.tetrahedra}[mesh.dim]
    measure = _cell_measure(mesh)
    share = measure / cells.shape[1]
    return np.bincount(
        cells.ravel(), weights=np.repeat(share, cells.shape[1]), minlength=len(mesh.nodes)
    )


def gauss_points(mesh: Mesh, order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Physical Gauss points of the mesh cells (refinement particles, paper section 3).

    Uses gmsh's rule ``"Gauss<order>"`` on the reference triangle (segment in 1D, tetrahedron
    in 3D), exact for polynomials of total degree ``order``, mapped affinely onto each cell:
    ``x = x0 + J u``, weight ``= w det J`` (what ``getJacobians`` gives for straight cells).

    Parameters
    ----------
    mesh : Mesh
    order : int
        Polynomial degree the rule integrates exactly (>= 1).

    Returns
    -------
    points : (q, d) float64
    weights : (q,) float64
        Sum to the mesh area (volume in 3D).
    cell : (q,) int64
        The triangle (segment, tetrahedron) each point belongs to.
    """
    if int(order) != order or order < 1:
        raise ConfigError(f"order must be an integer >= 1, got {order}")
    gmsh = meshing.import_gmsh()
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        element_type = {1: 1, 2: 2, 3: 4}[mesh.dim]  # gmsh's segment, triangle, tetrahedron
        local, reference_weights = gmsh.model.mesh.getIntegrationPoints(
            element_type, f"Gauss{int(order)}"
        )
    finally:
        gmsh.finalize()
    local = np.asarray(local).reshape(-1, 3)
    reference_weights = np.asarray(reference_weights)
    cells = {1: mesh.segments, 2: mesh.triangles, 3: mesh.tetrahedra}[mesh.dim]
    origin = mesh.nodes[cells[:, 0]]
    if mesh.dim > 1:
        # Reference triangle (0,0), (1,0), (0,1) (tetrahedron: and (0,0,1)): the columns of J
        # are the edges from node 0
        dim = mesh.dim
        edges = np.stack([mesh.nodes[cells[:, k]] - origin for k in range(1, dim + 1)], axis=2)
        points = origin[:, None, :] + np.einsum("mij,qj->mqi", edges, local[:, :dim])
        det = np.linalg.det(edges) if dim == 3 else \
            edges[:, 0, 0] * edges[:, 1, 1] - edges[:, 0, 1] * edges[:, 1, 0]
    else:
        # Reference segment [-1, 1].
        half = 0.5 * (mesh.nodes[cells[:, 1]] - origin)
        points = origin[:, None, :] + half[:, None, :] * (local[None, :, :1] + 1.0)
        det = half[:, 0]
    weights = np.abs(det)[:, None] * reference_weights[None, :]
    cell = np.repeat(np.arange(len(cells), dtype=np.int64), len(reference_weights))
    return points.reshape(-1, mesh.dim), weights.ravel(), cell


def refinement_particles(mesh: Mesh, order: int) -> ParticleSet:
    """The Gauss points of the mesh as refinement particles (kind :data:`REFINEMENT`).

    Volume is the Gauss weight; ``spacing`` is the mean weight's d-th root (d the mesh's
    dimension). The points stay in cell order (they are activated in sets, not streamed).

    Parameters
    ----------
    mesh : Mesh
    order : int
        Degree of the Gauss rule, see :func:`gauss_points`.
    """
    points, weights, _ = gauss_points(mesh, order)
    n = len(points)
    return ParticleSet(
        x=points,
        volume=weights,
        kind=np.full(n, REFINEMENT, dtype=np.int8),
        parent=np.full(n, -1, dtype=np.int64),
        is_boundary=np.zeros(n, dtype=bool),
        spacing=float(np.mean(weights) ** (1.0 / mesh.dim)),
    )


# --------------------------------------------------------------------------- ordering


def morton_order(x: np.ndarray, bbox: np.ndarray) -> np.ndarray:
    """Permutation that sorts points along a Morton (Z-order) curve over a bounding box.

    Parameters
    ----------
    x : (n, d) array, d in {1, 2, 3}
    bbox : (2, d) array
        Lower and upper corners.

    Returns
    -------
    (n,) int64
        Stable: ties keep their input order.
    """
    x = np.asarray(x, dtype=np.float64)
    lower, upper = np.asarray(bbox[0], dtype=np.float64), np.asarray(bbox[1], dtype=np.float64)
    cells = (1 << MORTON_BITS) - 1
    scaled = (x - lower) / np.where(upper > lower, upper - lower, 1.0)
    q = np.clip(np.round(scaled * cells), 0, cells).astype(np.uint64)
    key = np.zeros(len(x), dtype=np.uint64)
    dim = x.shape[1]
    for bit in range(MORTON_BITS):  # interleave: bit b of axis k goes to bit d b + k
        for k in range(dim):
            key |= ((q[:, k] >> np.uint64(bit)) & np.uint64(1)) << np.uint64(dim * bit + k)
    return np.argsort(key, kind="stable").astype(np.int64)


# --------------------------------------------------------------------------- helpers


def _lattice_points(domain: Domain, spacing: float) -> np.ndarray:
    lower, upper = domain.bbox
    counts = np.floor((upper - lower) / spacing + 1e-9).astype(int) + 1
    axes = [lower[k] + spacing * np.arange(counts[k]) for k in range(domain.dim)]
    return np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")], axis=1)


def _clear_of_boundary(domain: Domain, points: np.ndarray, spacing: float) -> np.ndarray:
    """The points inside the domain and at least BOUNDARY_CLEARANCE spacings from its boundary."""
    points = points[domain.contains(points)]
    return points[domain.distance_to_boundary(points) >= BOUNDARY_CLEARANCE * spacing]


def _uniform_points(
    domain: Domain, spacing: float, count: int, rng: np.random.Generator
) -> np.ndarray:
    """``count`` uniform random points in the domain, clear of the boundary (rejection)."""
    lower, upper = domain.bbox
    accepted: list[np.ndarray] = []
    total = 0
    for _ in range(1000):
        batch = lower + (upper - lower) * rng.random((2 * count, domain.dim))
        batch = _clear_of_boundary(domain, batch, spacing)
        accepted.append(batch)
        total += len(batch)
        if total >= count:
            return np.vstack(accepted)[:count]
    raise ConfigError(
        f"spacing={spacing}: could not place {count} random points in '{domain.name}'"
    )


def _domain_particles(
    domain: Domain, boundary: np.ndarray, interior: np.ndarray, volume: np.ndarray, spacing: float
) -> ParticleSet:
    """Boundary and interior points as one Morton-ordered set of domain particles."""
    x = np.vstack([boundary, interior])
    if len(interior) == 0:
        raise ConfigError(f"spacing={spacing}: no interior particles fit in '{domain.name}'")
    is_boundary = np.zeros(len(x), dtype=bool)
    is_boundary[: len(boundary)] = True
    order = morton_order(x, domain.bbox)
    n = len(x)
    return ParticleSet(
        x=np.ascontiguousarray(x[order]),
        volume=np.ascontiguousarray(volume[order], dtype=np.float64),
        kind=np.full(n, DOMAIN, dtype=np.int8),
        parent=np.full(n, -1, dtype=np.int64),
        is_boundary=is_boundary[order],
        spacing=float(spacing),
    )


def _cell_measure(mesh: Mesh) -> np.ndarray:
    """Area of each triangle (length of each segment in 1D)."""
    if mesh.dim == 1:
        return np.abs(mesh.nodes[mesh.segments[:, 1], 0] - mesh.nodes[mesh.segments[:, 0], 0])
    if mesh.dim == 3:
        corner = mesh.nodes[mesh.tetrahedra]
        return np.abs(np.linalg.det(corner[:, 1:] - corner[:, :1])) / 6.0
    a, b, c = (mesh.nodes[mesh.triangles[:, k]] for k in range(3))
    return 0.5 * np.abs(
        (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    )
