"""Ghost value maps: each ghost's value as a sparse linear map of the domain values,
``f_ghost = G f_domain``, folded into the operators once. Three kinds (``boundary.ghosts``):
``parent`` (Eq. 90 as printed), ``mirror`` (layers valued by interpolation at their mirror
points) and ``image`` (near-wall particles reflected across the wall).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.spatial import cKDTree

from sphpf import NumericalError
from sphpf.approx import build_interpolants
from sphpf.boundary.distance import chord_neighbours, smooth_pieces
from sphpf.boundary.ghosts import Ghosts
from sphpf.particles import DOMAIN, ParticleSet

# Domain particles a mirror point needs within the interpolation radius (quadratic MLS has 6
# terms; a few more keep its moment matrix well posed).
MIN_MIRROR_NEIGHBOURS = 10
# A ghost is dropped when another wall is nearer to it than this fraction of its depth.
OWN_SIDE_SLACK = 0.1


@dataclass(frozen=True, eq=False)
class GhostMap:
    """Ghost particles whose values are linear in the domain particles' values.

    ``f_ghost = matrix @ f_domain``: a scene folds the ghosts into its operator once
    (``L_dd + L_dg @ matrix``) and never touches them in its time loop.

    Attributes
    ----------
    x : (g, d) float64
        Ghost positions.
    parent : (g,) int64
        The boundary particle each ghost was built from.
    normal : (g, d) float64
        Outward unit normal at the parent.
    layer : (g,) int64
        Layer number k (distance from the wall in spacings, rounded); 1 for parent ghosts;
        0 for the corner-fill ghosts of :func:`mirror_map`.
    matrix : (g, n) scipy.sparse.csr_matrix
        The map from the n domain particles' values to the ghosts' values.
    """

    x: np.ndarray
    parent: np.ndarray
    normal: np.ndarray
    layer: np.ndarray
    matrix: csr_matrix


def parent_map(particles: ParticleSet, ghosts: Ghosts) -> GhostMap:
    """The paper's ghosts (Eqs. 89-90): each carries its parent's value, ``f(x_v) = f(x_B)``.

    Parameters
    ----------
    particles : ParticleSet
        Domain particles (no ghosts appended).
    ghosts : Ghosts
        From :func:`ghost_particles` on ``particles``.
    """
    count = len(ghosts.x)
    matrix = csr_matrix(
        (np.ones(count), (np.arange(count), ghosts.parent)), shape=(count, len(particles))
    )
    return GhostMap(ghosts.x, ghosts.parent, ghosts.normal, np.ones(count, dtype=np.int64),
                    matrix)


def mirror_map(
    particles: ParticleSet,
    ghosts: Ghosts,
    support: float,
    *,
    family: str = "mls_s4",
    h: float = 2.5,
    corners: bool = True,
) -> GhostMap:
    """Mirrored ghosts: layers out to the support radius, valued at their mirror points.

    For each boundary particle ``x_B`` with outward normal ``n`` and spacing ``s``: ghosts at
    ``x_B + k s n``, ``k = 1..K``, ``K = floor(support / s)``, each carrying the value
    interpolated (family ``family``, support ``h s``) from the domain particles at its mirror
    point ``x_B - k s n``. Zero flux makes ``f`` even across the wall to third order
    (``f(x_B + d n) - f(x_B - d n) = 2 d f_n + O(d^3)``), so a domain particle near the wall
    sees a full, nearly symmetric stencil instead of the one-sided one that Brookshaw's
    Laplacian is inconsistent on.

    With ``corners``, a convex corner particle ``x_C`` (where the boundary turns by more than
    ``CORNER_TURN_DEGREES``), whose neighbours on the two edges have normals ``a`` and ``b``,
    gets the quadrant outside it instead of its own normal layers: ghosts at
    ``x_C + s (i a + j b)``, ``i, j >= 1``, within the support radius, valued at the point
    image ``x_C - s (i a + j b)`` (exact images for a right-angled corner: the even
    extension across both walls).

    Parameters
    ----------
    particles : ParticleSet
        Domain particles (no ghosts appended).
    ghosts : Ghosts
        From :func:`ghost_particles` on ``particles`` (only its normals are used).
    support : float
        Support radius of the operator the ghosts serve (coordinate units).
    family : str
        Interpolant family for the mirror points (a key of ``sphpf.approx.FAMILIES``).
    h : float
        Its support radius in spacings.
    corners : bool
        Fill the quadrant outside convex corners.

    Returns
    -------
    GhostMap
        ``matrix`` holds the interpolation weights (each row sums to 1).
    """
    is_domain = particles.kind == DOMAIN
    domain_index = np.flatnonzero(is_domain)
    spacing = particles.spacing
    layers = max(1, int(np.floor(support / spacing * (1.0 + 1e-9))))
    boundary_x = particles.x[ghosts.parent]
    normal = ghosts.normal
    fill = np.zeros(len(ghosts.parent), dtype=bool)
    corner_rows: list[tuple[int, np.ndarray]] = []
    if corners and particles.dim == 2 and len(boundary_x) > 2:
        first, second = chord_neighbours(boundary_x, 3.0 * spacing)
        _, is_corner = smooth_pieces(boundary_x, first, second)
        for c in np.flatnonzero(is_corner):
            a, b = normal[first[c]], normal[second[c]]
            towards_a = boundary_x[first[c]] - boundary_x[c]
            towards_b = boundary_x[second[c]] - boundary_x[c]
            # Convex: each neighbour lies behind the other edge's outward normal.
            if towards_a @ b < 0 and towards_b @ a < 0:
                fill[c] = True
                steps = np.array([(i, j) for i in range(1, layers + 1)
                                  for j in range(1, layers + 1)], dtype=np.float64)
                offset = spacing * (steps[:, :1] * a + steps[:, 1:] * b)
                offset = offset[np.linalg.norm(offset, axis=1) <= support * (1.0 + 1e-9)]
                corner_rows.append((int(c), offset))
    k = np.arange(1, layers + 1, dtype=np.float64)
    rows = np.flatnonzero(~fill)
    offset = spacing * k[None, :, None] * normal[rows, None, :]  # (b, K, d)
    offsets = [offset.reshape(-1, particles.dim)]
    owner = [np.repeat(rows, layers)]
    layer = [np.tile(np.arange(1, layers + 1, dtype=np.int64), len(rows))]
    for c, corner_offset in corner_rows:
        offsets.append(corner_offset)
        owner.append(np.full(len(corner_offset), c, dtype=np.int64))
        layer.append(np.zeros(len(corner_offset), dtype=np.int64))
    offsets = np.vstack(offsets)
    owner = np.concatenate(owner)
    layer = np.concatenate(layer)
    origin = boundary_x[owner]
    keep = own_side(origin + offsets, np.linalg.norm(offsets, axis=1), boundary_x)
    offsets, owner, layer, origin = offsets[keep], owner[keep], layer[keep], origin[keep]
    matrix = interpolation_rows(origin - offsets, particles, domain_index, family, h * spacing)
    return GhostMap(origin + offsets, ghosts.parent[owner], normal[owner], layer, matrix)


def own_side(x: np.ndarray, depth: np.ndarray, boundary_x: np.ndarray,
              slack: float = OWN_SIDE_SLACK) -> np.ndarray:
    """Whether each ghost at ``depth`` from its own wall is no nearer to another wall.

    Past a concave wall's centre of curvature, or across a gap narrower than twice its
    depth (a thin cavity), a ghost is nearer to the opposite wall, whose particles would
    see it with the wrong value: such ghosts are dropped.
    """
    if len(x) == 0:
        return np.zeros(0, dtype=bool)
    distance, _ = cKDTree(boundary_x).query(x)
    return distance >= (1.0 - slack) * depth


def interpolation_rows(
    points: np.ndarray, particles: ParticleSet, domain_index: np.ndarray, family: str,
    radius: float, tries: int = 4, growth: float = 1.25, tolerance: float = 1e-6,
    min_neighbours: int = MIN_MIRROR_NEIGHBOURS,
) -> csr_matrix:
    """Interpolation weights at ``points`` from the domain particles, as a sparse matrix.

    A point whose neighbourhood cannot carry the family's polynomial basis (a void among
    random particles) is retried with a support radius ``growth`` times larger, up to
    ``tries`` times; then the build fails naming the point.
    """
    source = particles.x[domain_index]
    volume = particles.volume[domain_index]
    rows, cols, values = [], [], []
    todo = np.arange(len(points))
    tree = cKDTree(source)
    for _ in range(tries):
        # A quadratic basis needs a few more neighbours than its 6 terms to be well posed.
        enough = tree.query_ball_point(points[todo], radius, return_length=True) >= \
            min_neighbours
        batch = todo[enough]
        if len(batch):
            interp = build_interpolants(family, points[batch], source, radius, volume=volume,
                                        max_reproduction_error=np.inf)
            good = interp.reproduction_error <= tolerance
            pair_row = np.repeat(np.arange(len(batch)), np.diff(interp.indptr))
            take = good[pair_row]
            rows.append(batch[pair_row[take]])
            cols.append(domain_index[interp.indices[take]])
            values.append(interp.N[take])
            todo = np.concatenate([todo[~enough], batch[~good]])
        if len(todo) == 0:
            break
        radius *= growth
    if len(todo):
        raise NumericalError(
            f"mirror ghosts: the mirror point {points[todo[0]].tolist()} has too few domain "
            f"particles around it for {family} even within {radius / growth:.4g}; use "
            "boundary.ghosts=parent or image, or a finer particles.spacing"
        )
    return csr_matrix((np.concatenate(values), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(len(points), len(particles)))


def image_map(
    particles: ParticleSet, ghosts: Ghosts, support: float, *, corners: bool = True
) -> GhostMap:
    """Image ghosts: the domain particles near a wall reflected across it, each carrying its
    source particle's value.

    A domain particle ``x`` within ``support`` of a smooth piece of the boundary is reflected
    across the piece's tangent line at its nearest boundary particle ``x_B`` (normal ``n``):
    ``x' = x + 2 ((x_B - x) . n) n``, ``f(x') = f(x)``. Zero flux makes ``f`` even across the
    wall to third order in the distance, and the ghosts are the near-wall particles' own
    mirror image, so a particle on the wall sees a stencil symmetric about it whatever the
    distribution. Each smooth piece reflects separately (a particle near a corner has an
    image across each edge); with ``corners``, a convex corner ``x_C`` adds point images
    ``2 x_C - x`` that land in the quadrant outside it. Images that fall on the inner side of
    their own nearest boundary particle (a thin part of the domain) are dropped.

    Parameters
    ----------
    particles : ParticleSet
        Domain particles (no ghosts appended).
    ghosts : Ghosts
        From :func:`ghost_particles` on ``particles`` (its normals are used).
    support : float
        Support radius of the operator the ghosts serve.
    corners : bool
        Add point images at convex corners.

    Returns
    -------
    GhostMap
        ``matrix`` has one 1 per row (the source particle); ``parent`` is the boundary
        particle reflected at (the corner for point images); ``layer`` the distance from the
        wall in spacings, rounded up.
    """
    spacing = particles.spacing
    boundary_index = ghosts.parent
    boundary_x = particles.x[boundary_index]
    normal = ghosts.normal
    first, second = chord_neighbours(boundary_x, 3.0 * spacing)
    piece, is_corner = smooth_pieces(boundary_x, first, second)
    source = np.flatnonzero((particles.kind == DOMAIN) & ~particles.is_boundary)
    tree = cKDTree(boundary_x)
    near = tree.query_ball_point(particles.x[source], support * (1.0 + 1e-9))
    images, sources, parents, normals = [], [], [], []
    for row, candidates in enumerate(near):
        if not candidates:
            continue
        x = particles.x[source[row]]
        candidates = np.asarray(candidates)
        distance = np.linalg.norm(boundary_x[candidates] - x, axis=1)
        smooth = ~is_corner[candidates]
        for label in np.unique(piece[candidates[smooth]]):
            on_piece = smooth & (piece[candidates] == label)
            b = candidates[on_piece][np.argmin(distance[on_piece])]
            depth = (boundary_x[b] - x) @ normal[b]
            if depth <= 0.0:
                continue
            images.append(x + 2.0 * depth * normal[b])
            sources.append(source[row])
            parents.append(b)
            normals.append(normal[b])
        if corners:
            for c in candidates[~smooth]:
                a, bn = normal[first[c]], normal[second[c]]
                towards_a = boundary_x[first[c]] - boundary_x[c]
                towards_b = boundary_x[second[c]] - boundary_x[c]
                image = 2.0 * boundary_x[c] - x
                if towards_a @ bn < 0 and towards_b @ a < 0 and (image - boundary_x[c]) @ a > 0 \
                        and (image - boundary_x[c]) @ bn > 0:
                    images.append(image)
                    sources.append(source[row])
                    parents.append(c)
                    normals.append(normal[c])
    images = np.array(images).reshape(-1, particles.dim)
    parents = np.asarray(parents, dtype=np.int64)
    normals = np.array(normals).reshape(-1, particles.dim)
    sources = np.asarray(sources, dtype=np.int64)
    # Guard: an image must lie outside, seen from its own nearest boundary particle, and on
    # its own wall's side of a narrow gap or a concave wall's centre of curvature.
    if len(images):
        _, nearest = tree.query(images)
        keep = np.sum((images - boundary_x[nearest]) * normal[nearest], axis=1) > 0
        depth = 0.5 * np.linalg.norm(images - particles.x[sources], axis=1)
        keep &= own_side(images, depth, boundary_x)
        images, parents, normals, sources = images[keep], parents[keep], normals[keep], \
            sources[keep]
    count = len(images)
    matrix = csr_matrix((np.ones(count), (np.arange(count), sources)),
                        shape=(count, len(particles)))
    depth = np.linalg.norm(images - particles.x[sources], axis=1) / 2.0
    layer = np.ceil(depth / spacing - 1e-9).astype(np.int64)
    return GhostMap(images, boundary_index[parents], normals, layer, matrix)
