"""The boundary's distance field and outward normals, from the boundary particles alone
(paper Eqs. 84-88; steps 1-3, 5 and 6 of :mod:`sphpf.boundary`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from itertools import product

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from sphpf import ConfigError

# Radius (in grid cells) of the vertex neighbourhood used for the structure tensor and the
# gradient fit; the band must reach past it.
FIT_RADIUS_CELLS = 2.5
# A boundary particle whose two chords turn by more than this is a corner (a square's turn by
# 90); a smooth curve resolved by >= 4 spacings across turns by < 30 per particle.
CORNER_TURN_DEGREES = 45.0
# Interior particles consulted to tell the inside probe from the outside one.
INTERIOR_NEIGHBOURS = 8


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
    first, second = chord_neighbours(boundary_x, 3.0 * cell_size)
    boundary_piece, is_corner = smooth_pieces(boundary_x, first, second)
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


def chord_neighbours(boundary_x: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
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


def smooth_pieces(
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
