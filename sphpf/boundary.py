"""Zero-flux ghost particles from the boundary particles (paper section 2.2.3, Eqs. 84-90).

The construction, done once in pre-processing:

1. The background book-keeping grid (cell size ~ the spacing): the cells that hold a
   boundary particle ("boundary-embedded" cells) and a band of ``band`` cells around them.
2. On the vertices ``x_e`` of those cells, the unsigned distance ``phi(x_e)`` to the
   boundary traced by the boundary particles (Eq. 85): to the nearest particle or to a chord
   joining it to a neighbouring boundary particle. Chords meeting at a sharp turn mark a
   corner; the chains of chords between corners are the smooth pieces of the boundary.
3. A normal line at each boundary particle from the unsigned distance: the leading
   eigenvector of the structure tensor ``sum w phi^2 grad(phi) grad(phi)^T`` over the nearby
   vertices. ``grad(phi)`` flips across the boundary; its outer product does not.
4. Inside and outside probe particles ``x_B -/+ delta_1 m`` along that line (Eqs. 87-88).
   Which side is inside is read from the domain particles: the interior particles near
   ``x_B`` lie on the inside. (The paper leaves this choice implicit; the particles are the
   one description of "inside" a meshfree method always has.)
5. Each vertex takes the sign of its nearest boundary particle's nearer probe: ``Phi = -phi``
   when it is closer to the inside probe, ``+phi`` otherwise (Eq. 86).
6. The outward normal ``n = grad(Phi) / |grad(Phi)|`` at ``x_B``, from a weighted
   least-squares quadratic fit of the signed distance on the nearby vertices of the
   particle's own smooth piece (so a corner does not tilt its neighbours' normals), and one
   ghost per boundary particle at ``x_v = x_B + delta_2 n`` (Eq. 89).

At every step the ghost takes its parent's value, ``f(x_v) = f(x_B)`` (Eq. 90), which makes
``grad f . n = 0`` at the boundary (Eq. 91): :func:`copy_parents`.

``signed=False`` stops after step 3 and orients each normal line away from the centroid of
the boundary particles, the only "outward" an unsigned distance has: right on the outer
boundary of a star-shaped domain, wrong at a cavity, whose ghosts land inside the domain
(the failure of the paper's Fig. 5).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from itertools import product
from pathlib import Path

import numba
import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from sphpf import ConfigError
from sphpf.particles import DOMAIN, GHOST, ParticleSet

# Radius (in grid cells) of the vertex neighbourhood used for the structure tensor and the
# gradient fit; the band must reach past it.
FIT_RADIUS_CELLS = 2.5
# A boundary particle whose two chords turn by more than this is a corner (a square's turn by
# 90); a smooth curve resolved by >= 4 spacings across turns by < 30 per particle.
CORNER_TURN_DEGREES = 45.0
# Interior particles consulted to tell the inside probe from the outside one.
INTERIOR_NEIGHBOURS = 8
# Domain particles a mirror point needs within the interpolation radius (quadratic MLS has 6
# terms; a few more keep its moment matrix well posed).
MIN_MIRROR_NEIGHBOURS = 10
# A ghost is dropped when another wall is nearer to it than this fraction of its depth.
OWN_SIDE_SLACK = 0.1


@dataclass(frozen=True, eq=False)
class DistanceGrid:
    """The distance to the boundary particles on the vertices of the band of grid cells.

    Attributes
    ----------
    vertices : (v, d) float64
        Vertices of the boundary-embedded cells and of the band around them.
    phi : (v,) float64
        Distance to the boundary the particles trace (Eq. 85); signed (Eq. 86, negative
        inside) once returned by :func:`signed_distance`.
    foot : (v, d) float64
        The nearest boundary point (a particle, or a point of a chord between two).
    nearest : (v,) int64
        Index (into the boundary particles) of each vertex's nearest boundary particle.
    piece : (v,) int64
        The smooth boundary piece (or the corner) the foot belongs to.
    boundary_piece : (b,) int64
        The smooth piece of each boundary particle; a corner particle is a piece of its own.
    is_corner : (b,) bool
        Boundary particles where the boundary turns by more than ``CORNER_TURN_DEGREES``.
    cell_size : float
        Edge of a grid cell.
    """

    vertices: np.ndarray
    phi: np.ndarray
    foot: np.ndarray
    nearest: np.ndarray
    piece: np.ndarray
    boundary_piece: np.ndarray
    is_corner: np.ndarray
    cell_size: float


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


def unsigned_distance(boundary_x: np.ndarray, cell_size: float, band: int = 3) -> DistanceGrid:
    """Distance to the boundary particles on the band's grid vertices (Eq. 85).

    In 2D the distance is to the chords that join each boundary particle to its neighbours
    on either side (found among the boundary particles within ``3 * cell_size``), which is
    Eq. 85's ``min |x - x_B|`` with ``x_B`` running over the boundary that the particles
    trace. Nearest-particle distance alone has a cone at every particle, whose gradient near
    ``x_B`` points anywhere; the chords remove it (error ~ curvature x spacing^2 / 8). In 1D
    the boundary particles are isolated points and the distance is to the nearest one.

    Parameters
    ----------
    boundary_x : (b, d) array
        Boundary particle positions.
    cell_size : float
        Edge of the background grid's cells (> 0), about the particle spacing.
    band : int
        Cells of band on each side of the boundary-embedded cells (>= 1).

    Returns
    -------
    DistanceGrid
        With the unsigned distance.
    """
    if not cell_size > 0:
        raise ConfigError(f"cell_size must be > 0, got {cell_size}")
    if int(band) != band or band < 1:
        raise ConfigError(f"band must be an integer >= 1, got {band}")
    boundary_x = np.asarray(boundary_x, dtype=np.float64)
    dim = boundary_x.shape[1]
    origin = boundary_x.min(axis=0) - (band + 1) * cell_size
    embedded = np.unique(np.floor((boundary_x - origin) / cell_size).astype(np.int64), axis=0)
    offsets = np.array(list(product(range(-band, band + 1), repeat=dim)), dtype=np.int64)
    cells = np.unique((embedded[:, None, :] + offsets[None, :, :]).reshape(-1, dim), axis=0)
    corners = np.array(list(product((0, 1), repeat=dim)), dtype=np.int64)
    vertex_index = np.unique((cells[:, None, :] + corners[None, :, :]).reshape(-1, dim), axis=0)
    vertices = origin + cell_size * vertex_index.astype(np.float64)
    _, nearest = cKDTree(boundary_x).query(vertices)
    first, second = _chord_neighbours(boundary_x, 3.0 * cell_size)
    boundary_piece, is_corner = _smooth_pieces(boundary_x, first, second)
    foot = boundary_x[nearest]
    piece = boundary_piece[nearest]
    for neighbour in (first, second):
        other = neighbour[nearest]
        has = np.flatnonzero(other >= 0)
        a, b = boundary_x[nearest[has]], boundary_x[other[has]]
        t = np.clip(
            np.sum((vertices[has] - a) * (b - a), axis=1) / np.sum((b - a) ** 2, axis=1), 0, 1
        )
        on_chord = a + t[:, None] * (b - a)
        closer = np.linalg.norm(vertices[has] - on_chord, axis=1) < np.linalg.norm(
            vertices[has] - foot[has], axis=1
        )
        rows = has[closer]
        foot[rows] = on_chord[closer]
        # A chord belongs to the smooth piece of its end that is not a corner.
        a_index, b_index = nearest[rows], other[rows]
        piece[rows] = np.where(is_corner[a_index], boundary_piece[b_index], boundary_piece[a_index])
    return DistanceGrid(
        vertices=vertices,
        phi=np.linalg.norm(vertices - foot, axis=1),
        foot=foot,
        nearest=nearest.astype(np.int64),
        piece=piece,
        boundary_piece=boundary_piece,
        is_corner=is_corner,
        cell_size=float(cell_size),
    )


def _chord_neighbours(boundary_x: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """For each boundary particle, its nearest boundary neighbour and the nearest one on the
    other side (more than 60 degrees away seen from the particle); -1 where there is none."""
    count = min(8, len(boundary_x))
    distance, index = cKDTree(boundary_x).query(boundary_x, k=count, distance_upper_bound=reach)
    distance, index = (
        distance.reshape(len(boundary_x), count),
        index.reshape(len(boundary_x), count),
    )
    valid = np.isfinite(distance)
    valid[:, 0] = False  # the particle itself
    first = np.full(len(boundary_x), -1, dtype=np.int64)
    second = np.full(len(boundary_x), -1, dtype=np.int64)
    if count < 2:
        return first, second
    has_first = valid[:, 1]
    first[has_first] = index[has_first, 1]
    direction = boundary_x[np.where(valid, index, 0)] - boundary_x[:, None, :]
    direction /= np.maximum(np.linalg.norm(direction, axis=2, keepdims=True), 1e-300)
    cosine = np.einsum("bkd,bd->bk", direction, direction[:, 1, :])
    other_side = valid & (cosine < 0.5) & has_first[:, None]
    has_second = other_side.any(axis=1)
    second[has_second] = index[has_second, np.argmax(other_side[has_second], axis=1)]
    return first, second


def _smooth_pieces(
    boundary_x: np.ndarray, first: np.ndarray, second: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Label the smooth pieces of the boundary: chains of chords between corners.

    A fit of the distance across a corner would round it and tilt the normals of the corner's
    neighbours; fitting on the particle's own piece keeps a straight edge's normals exact.
    """
    n = len(boundary_x)
    both = (first >= 0) & (second >= 0)
    is_corner = np.zeros(n, dtype=bool)
    towards_first = boundary_x[first[both]] - boundary_x[both]
    towards_second = boundary_x[second[both]] - boundary_x[both]
    cosine = np.sum(towards_first * towards_second, axis=1) / (
        np.linalg.norm(towards_first, axis=1) * np.linalg.norm(towards_second, axis=1)
    )
    # The turn is 180 degrees minus the angle between the two chords.
    is_corner[both] = cosine > -np.cos(np.radians(CORNER_TURN_DEGREES))
    rows, cols = [], []
    for neighbour in (first, second):
        joined = (neighbour >= 0) & ~is_corner & ~is_corner[np.maximum(neighbour, 0)]
        rows.append(np.flatnonzero(joined))
        cols.append(neighbour[joined])
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    count, label = connected_components(graph, directed=False)
    label = label.astype(np.int64)
    label[is_corner] = count + np.arange(int(is_corner.sum()))
    return label, is_corner


def normal_lines(boundary_x: np.ndarray, grid: DistanceGrid) -> np.ndarray:
    """Unit normal lines (sign undetermined) at the boundary particles from the unsigned distance.

    The leading eigenvector of ``sum_e w_e phi_e^2 g_e g_e^T`` over vertices within
    ``FIT_RADIUS_CELLS`` cells of ``x_B``, where ``g_e = (x_e - foot_e) / phi_e`` is the
    gradient of the unsigned distance at vertex ``e``.

    Parameters
    ----------
    boundary_x : (b, d) array
    grid : DistanceGrid
        Unsigned distance.

    Returns
    -------
    (b, d) float64
    """
    owner, vertex, weight = _vertex_pairs(boundary_x, grid)
    # phi * grad(phi) = x_e - foot_e: weighting by phi^2 silences the vertices next to the
    # boundary, where the direction to the nearest particle is not the normal.
    offset = grid.vertices[vertex] - grid.foot[vertex]
    dim = boundary_x.shape[1]
    tensor = np.zeros((len(boundary_x), dim, dim))
    np.add.at(tensor, owner, weight[:, None, None] * offset[:, :, None] * offset[:, None, :])
    _, eigenvectors = np.linalg.eigh(tensor)
    return eigenvectors[:, :, -1]  # eigh sorts eigenvalues ascending


def orient_outward(boundary_x: np.ndarray, lines: np.ndarray, interior_x: np.ndarray) -> np.ndarray:
    """Orient normal lines out of the domain: the nearby interior particles lie behind them.

    Parameters
    ----------
    boundary_x : (b, d) array
    lines : (b, d) array
        Unit normal lines of either sign.
    interior_x : (m, d) array
        Domain particles off the boundary.

    Returns
    -------
    (b, d) float64
        ``lines`` with each row's sign chosen so that the sum over its
        ``INTERIOR_NEIGHBOURS`` nearest interior particles of the unit direction towards
        them, projected on the line, is negative.
    """
    if len(interior_x) == 0:
        raise ConfigError("particles: no interior particles to tell inside from outside")
    count = min(INTERIOR_NEIGHBOURS if boundary_x.shape[1] > 1 else 2, len(interior_x))
    _, neighbour = cKDTree(interior_x).query(boundary_x, k=count)
    neighbour = neighbour.reshape(len(boundary_x), count)
    towards = interior_x[neighbour] - boundary_x[:, None, :]
    towards /= np.linalg.norm(towards, axis=2, keepdims=True)
    interior_side = np.einsum("bkd,bd->b", towards, lines)
    return np.where((interior_side > 0)[:, None], -lines, lines)


def signed_distance(
    boundary_x: np.ndarray, grid: DistanceGrid, lines: np.ndarray, delta1: float
) -> DistanceGrid:
    """Sign the distance with the inside/outside probe particles (Eqs. 86-88).

    Parameters
    ----------
    boundary_x : (b, d) array
    grid : DistanceGrid
        Unsigned distance.
    lines : (b, d) array
        Unit normals at the boundary particles, already pointing out of the domain (only
        their orientation is used).
    delta1 : float
        Distance of the probes from the boundary particle (> 0).

    Returns
    -------
    DistanceGrid
        ``phi`` negative inside the domain, positive outside.
    """
    outside_probe = boundary_x + delta1 * lines  # Eq. 87
    inside_probe = boundary_x - delta1 * lines  # Eq. 88
    to_outside = np.linalg.norm(grid.vertices - outside_probe[grid.nearest], axis=1)
    to_inside = np.linalg.norm(grid.vertices - inside_probe[grid.nearest], axis=1)
    sign = np.where(to_inside < to_outside, -1.0, 1.0)
    return replace(grid, phi=sign * grid.phi)


def distance_gradient(boundary_x: np.ndarray, grid: DistanceGrid) -> np.ndarray:
    """Gradient of the grid's distance at the boundary particles.

    A weighted least-squares fit of a quadratic polynomial in ``x - x_B`` to ``phi`` on the
    vertices within ``FIT_RADIUS_CELLS`` cells whose foot lies on the particle's own smooth
    piece of boundary, weights ``(1 - r / R)^2``.

    Parameters
    ----------
    boundary_x : (b, d) array
    grid : DistanceGrid

    Returns
    -------
    (b, d) float64
    """
    owner, vertex, weight = _vertex_pairs(boundary_x, grid)
    dim = boundary_x.shape[1]
    # Local coordinates in cell units keep the normal matrix well scaled.
    local = (grid.vertices[vertex] - boundary_x[owner]) / grid.cell_size
    columns = [np.ones(len(local))] + [local[:, k] for k in range(dim)]
    columns += [local[:, k] * local[:, l] for k in range(dim) for l in range(k, dim)]
    basis = np.stack(columns, axis=1)
    size = basis.shape[1]
    normal_matrix = np.zeros((len(boundary_x), size, size))
    right_side = np.zeros((len(boundary_x), size))
    np.add.at(normal_matrix, owner, weight[:, None, None] * basis[:, :, None] * basis[:, None, :])
    np.add.at(right_side, owner, (weight * grid.phi[vertex])[:, None] * basis)
    # A hair of regularization: a particle with too few vertices gets a finite answer.
    normal_matrix += 1e-12 * np.eye(size)
    coefficients = np.linalg.solve(normal_matrix, right_side[:, :, None])[:, :, 0]
    return coefficients[:, 1 : 1 + dim] / grid.cell_size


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


# --------------------------------------------------------------------------- ghost maps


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
        first, second = _chord_neighbours(boundary_x, 3.0 * spacing)
        _, is_corner = _smooth_pieces(boundary_x, first, second)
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
    keep = _own_side(origin + offsets, np.linalg.norm(offsets, axis=1), boundary_x)
    offsets, owner, layer, origin = offsets[keep], owner[keep], layer[keep], origin[keep]
    matrix = _interpolation_rows(origin - offsets, particles, domain_index, family, h * spacing)
    return GhostMap(origin + offsets, ghosts.parent[owner], normal[owner], layer, matrix)


def _own_side(x: np.ndarray, depth: np.ndarray, boundary_x: np.ndarray,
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


def _interpolation_rows(
    points: np.ndarray, particles: ParticleSet, domain_index: np.ndarray, family: str,
    radius: float, tries: int = 4, growth: float = 1.25, tolerance: float = 1e-6,
) -> csr_matrix:
    """Interpolation weights at ``points`` from the domain particles, as a sparse matrix.

    A point whose neighbourhood cannot carry the family's polynomial basis (a void among
    random particles) is retried with a support radius ``growth`` times larger, up to
    ``tries`` times; then the build fails naming the point.
    """
    from sphpf import NumericalError
    from sphpf.approx import build_interpolants  # late: approx is the heavier import

    source = particles.x[domain_index]
    volume = particles.volume[domain_index]
    rows, cols, values = [], [], []
    todo = np.arange(len(points))
    tree = cKDTree(source)
    for _ in range(tries):
        # A quadratic basis needs a few more neighbours than its 6 terms to be well posed.
        enough = tree.query_ball_point(points[todo], radius, return_length=True) >= \
            MIN_MIRROR_NEIGHBOURS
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
    first, second = _chord_neighbours(boundary_x, 3.0 * spacing)
    piece, is_corner = _smooth_pieces(boundary_x, first, second)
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
        keep &= _own_side(images, depth, boundary_x)
        images, parents, normals, sources = images[keep], parents[keep], normals[keep], \
            sources[keep]
    count = len(images)
    matrix = csr_matrix((np.ones(count), (np.arange(count), sources)),
                        shape=(count, len(particles)))
    depth = np.linalg.norm(images - particles.x[sources], axis=1) / 2.0
    layer = np.ceil(depth / spacing - 1e-9).astype(np.int64)
    return GhostMap(images, boundary_index[parents], normals, layer, matrix)


def plot_particles(
    particles: ParticleSet, normals: np.ndarray, path: str | Path, title: str | None = None
) -> Path:
    """Save a PNG of the domain particles, the ghosts and their normals (paper Figs. 5-6).

    Parameters
    ----------
    particles : ParticleSet
        With ghosts appended (:func:`append_ghosts`).
    normals : (g, d) array
        The ghosts' normals, in the ghosts' order (``Ghosts.normal``).
    path : str or Path
        Where to write the PNG.
    title : str or None
        Figure title; None says how many ghosts and the spacing.

    Returns
    -------
    Path
    """
    # The object-oriented API with the Agg canvas: no global backend switch.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    def planar(x: np.ndarray) -> np.ndarray:
        return x if x.shape[1] == 2 else np.column_stack([x[:, 0], np.zeros(len(x))])

    ghost_index, parent_index = ghost_pairs(particles)
    if len(normals) != len(ghost_index):
        raise ValueError(f"normals: {len(normals)} rows for {len(ghost_index)} ghosts")
    x = planar(particles.x)
    normals = planar(np.asarray(normals, dtype=np.float64))
    interior = (particles.kind == DOMAIN) & ~particles.is_boundary
    figure = Figure(figsize=(7, 7), dpi=150)
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    dot = max(0.5, 2000.0 / max(len(x), 1))
    axes.scatter(*x[interior].T, s=dot, c="0.6", linewidths=0, label="domain particles")
    axes.scatter(
        *x[particles.is_boundary].T, s=2 * dot, c="k", linewidths=0, label="boundary particles"
    )
    axes.scatter(*x[ghost_index].T, s=3 * dot, c="tab:red", linewidths=0, label="ghost particles")
    axes.quiver(
        *x[parent_index].T, *normals.T, color="tab:blue", angles="xy", scale_units="xy",
        scale=1.0 / particles.spacing, width=0.002, label="outward normals",
    )  # fmt: skip
    axes.set_aspect("equal")
    # Below the axes, where it hides no particle.
    axes.legend(loc="upper center", bbox_to_anchor=(0.5, -0.06), ncol=4, fontsize=8, markerscale=3)
    axes.set_title(title or f"{len(ghost_index)} ghosts, spacing {particles.spacing:g}")
    path = Path(path)
    figure.savefig(path, bbox_inches="tight")
    return path


def _vertex_pairs(
    boundary_x: np.ndarray, grid: DistanceGrid
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(boundary particle, vertex, weight) for the vertices within the fit radius whose foot
    is on the particle's own smooth piece (all of them for a corner particle)."""
    radius = FIT_RADIUS_CELLS * grid.cell_size
    rows = cKDTree(grid.vertices).query_ball_point(boundary_x, radius)
    owner = np.repeat(np.arange(len(rows)), [len(r) for r in rows])
    vertex = np.concatenate([np.asarray(r, dtype=np.int64) for r in rows])
    same_piece = grid.is_corner[owner] | (grid.piece[vertex] == grid.boundary_piece[owner])
    owner, vertex = owner[same_piece], vertex[same_piece]
    r = np.linalg.norm(grid.vertices[vertex] - boundary_x[owner], axis=1)
    return owner, vertex, (1.0 - r / radius) ** 2
