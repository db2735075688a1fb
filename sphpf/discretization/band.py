"""The narrow band (paper section 3, Figs. 7 and 24): index sets on a local lattice plus a
rebuild predicate, and the operators the band steps on.

The band particles are the nodes of a lattice of spacing ``narrow_band.spacing``
(independent of ``particles.spacing``), identified by their integer key ``(i, j)``: a dense
key grid over the domain's bounding box (padded by two stencil radii) holds psi at every
node, so a node keeps its value while it is outside the band (0 liquid, 1 solid, within
``tol``) and identity survives rebuilds. The index sets are flat node ids:

- ``interface``: inside nodes with psi in (tol, 1 - tol), or a 0.5 crossing to a neighbour
  (a sharp seed)
- ``active``: inside nodes within ``half_width`` interface widths of the interface: psi is
  stepped here (Eq. 37)
- ``coefficient``: active plus a halo one stencil radius wide, where eps^2 and the
  anisotropy products are evaluated (their neighbours' values enter Eq. 37); past a wall
  it holds wall ghosts
- ``watch``: active nodes within ``rebuild_margin`` interface widths of the active set's
  edge. The rebuild predicate (the paper's): some watch node has psi in (tol, 1 - tol).

On a uniform lattice a full stencil's interpolant weights are the same for every node, so
the psi operators (gradient Eq. 19, Laplacian weights) are built once per (family, spacing)
(:mod:`sphpf.discretization.band_stencil`) and a rebuild is index bookkeeping. The
temperature reaches a node by Eq. 34 from the domain particles (with the ghosts folded in,
rows normalized to sum 1): those rows depend on the node's position only, are built for new
nodes only and cached by key (:mod:`sphpf.discretization.band_rows`), and carry the latent
heat back conservatively (transposed).

Walls (zero flux): the nodes past a wall within two stencil radii are ghosts valued at
their mirror points across the nearest wall, a linear map of inside nodes folded once
(:func:`wall_ghosts`) and refreshed after every psi step, like the domain particles' ghost
maps (:mod:`sphpf.boundary.maps`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy import ndimage

from sphpf import NumericalError
from sphpf.approx import build_interpolants
from sphpf.geometry.curves import closest_on_polylines

#: the 10-90 % width of Kobayashi's planar equilibrium profile
#: psi = (1 - tanh(x / (2 sqrt 2 eps))) / 2, in units of eps_bar: 4 sqrt(2) atanh(0.8)
WIDTH_PER_EPS_BAR = 4.0 * math.sqrt(2.0) * math.atanh(0.8)
# inside nodes this many cells or fewer from the nearest outside node are checked for a wall
# within 0.75 spacings (0.75 + sqrt(2) for a straight wall; the rest for curved walls and
# cavities a few cells across)
WALL_SEARCH_CELLS = 4.0
# a wall ghost's mirror point may lie this many spacings outside the domain (on the wall)
MIRROR_SLACK = 1e-3

#: a wall ghost's mirror point next to the wall, from inside lattice nodes (band spacings)
#: (a half disk of 3.5 holds ~19 nodes; of 2.5, ~8, whose quadratic fit can be singular)
MIRROR_FAMILY, MIRROR_H = "mls_s4", 3.5


def interface_width(eps_bar: float) -> float:
    """The interface width the band is measured in (0.062 at eps_bar = 0.01)."""
    return WIDTH_PER_EPS_BAR * eps_bar


# --------------------------------------------------------------------------- the lattice


@dataclass(frozen=True)
class Lattice:
    """The dense key grid: node ``(i, j)`` at ``origin + (i, j) spacing``, flat id
    ``j * nx + i``; ``inside`` marks nodes in the domain. The wall ghosts are the nodes
    outside it (past the outer wall or inside a cavity) within two stencil radii of an inside
    node: ``psi[ghost_ids] = ghost_map @ psi`` (:func:`wall_ghosts`)."""

    origin: np.ndarray
    spacing: float
    nx: int
    ny: int
    inside: np.ndarray  # (ny * nx,) bool
    ghost_ids: np.ndarray  # (g,) int64, ascending
    ghost_map: sp.csr_matrix  # (g, ny * nx), columns on inside nodes only, rows sum to 1
    volume: np.ndarray  # (ny * nx,) area of each node's cell inside the domain

    @property
    def size(self) -> int:
        return self.nx * self.ny

    @property
    def valued(self) -> np.ndarray:
        """Nodes that hold a meaningful psi: inside ones and the wall ghosts."""
        mask = self.inside.copy()
        mask[self.ghost_ids] = True
        return mask

    def points(self, ids: np.ndarray | None = None) -> np.ndarray:
        ids = np.arange(self.size) if ids is None else np.asarray(ids)
        return self.origin + self.spacing * np.column_stack([ids % self.nx, ids // self.nx])


def make_lattice(domain, spacing: float, reach_cells: float) -> Lattice:
    """The key grid over the domain's bounding box padded by ``ceil(reach_cells) + 2`` nodes
    (a node of the bounding box's lower corner sits on the lattice), with wall ghosts out to
    ``reach_cells`` spacings past the walls (two stencil radii: a coefficient node past the
    wall reads one stencil further)."""
    pad = int(math.ceil(reach_cells)) + 2
    lower, upper = domain.bbox
    n = np.ceil((upper - lower) / spacing - 1e-9).astype(int) + 1 + 2 * pad
    origin = lower - pad * spacing
    empty = sp.csr_matrix((0, int(n[0] * n[1])))
    lattice = Lattice(origin, float(spacing), int(n[0]), int(n[1]), np.zeros(0, bool),
                      np.zeros(0, np.int64), empty, np.zeros(0))
    points = lattice.points()
    inside = domain.contains(points)
    # nodes on a wall (off by round-off) are inside: a ghost there would mirror onto itself
    near = np.flatnonzero(~inside)
    inside[near[domain.distance_to_boundary(points[near]) < 1e-6 * spacing]] = True
    grid = inside.reshape(n[1], n[0])
    depth = ndimage.distance_transform_edt(~grid).ravel()
    ghost_ids = np.flatnonzero(~inside & (depth <= reach_cells * (1.0 + 1e-9)))
    # an inside node within 0.75 spacings of a wall has an outside node within about
    # 0.75 + sqrt(2) spacings: only nodes that near one need their distance to the walls
    # (measuring all of them was 0.22 s of every band run on the disk at 0.02)
    near_wall = ndimage.distance_transform_edt(grid).ravel() <= WALL_SEARCH_CELLS
    volume = node_volume(domain, points, inside, spacing, near_wall)
    lattice = Lattice(origin, float(spacing), int(n[0]), int(n[1]), inside, ghost_ids, empty,
                      volume)
    return Lattice(origin, float(spacing), int(n[0]), int(n[1]), inside, ghost_ids,
                   wall_ghosts(lattice, domain), volume)


def node_volume(domain, points: np.ndarray, inside: np.ndarray, spacing: float,
                near_wall: np.ndarray | None = None, samples: int = 8) -> np.ndarray:
    """Each inside node's cell area inside the domain (``samples^2`` midpoints of the cell
    near a wall, spacing^2 elsewhere): a node on a straight wall holds half a cell, at a
    corner a quarter, as the domain particles' volumes. The latent heat and the solid
    fraction weigh band nodes by it. ``near_wall`` (optional): a mask of the nodes that may
    lie within 0.75 spacings of a wall; the others hold a whole cell."""
    volume = np.where(inside, spacing**2, 0.0)
    near = np.flatnonzero(inside if near_wall is None else inside & near_wall)
    near = near[domain.distance_to_boundary(points[near]) < 0.75 * spacing]
    if len(near):
        u = (np.arange(samples) + 0.5) / samples - 0.5
        sub = np.column_stack([np.repeat(u, samples), np.tile(u, samples)]) * spacing
        where = (points[near, None, :] + sub[None, :, :]).reshape(-1, 2)
        volume[near] = spacing**2 * domain.contains(where).reshape(len(near), -1).mean(axis=1)
    return volume


def wall_ghosts(lattice: Lattice, domain) -> sp.csr_matrix:
    """Zero flux at the walls for the band: each ghost node ``x_g`` takes psi at its mirror
    point ``x_m = 2 p - x_g`` (``p`` its nearest boundary point, so ``x_m = x_g + 2 d n``;
    at a convex corner the point reflection, which is the even extension across both
    walls). The value is bilinear in the mirror point's lattice cell where its four corners
    are inside (positive weights: ghosts stay within psi's bounds), else, next to the wall,
    where a corner would be a ghost itself, MLS-S4 from the inside nodes within
    ``MIRROR_H`` spacings (rows sum to 1, linear fields exact), as the domain particles'
    mirror ghosts (:func:`sphpf.boundary.maps.mirror_map`)."""
    ghosts = lattice.ghost_ids
    if not len(ghosts):
        return sp.csr_matrix((0, lattice.size))
    x = lattice.points(ghosts)
    mirror = 2.0 * closest_on_polylines(x, domain.boundary) - x
    # a mirror on a wall is inside: a ghost beside a wall node off by round-off, or a ghost
    # on a curved wall itself (between the exact curve and its polyline: a node on the
    # hole of radius 0.5 at spacing 0.02 mirrors 1.4e-6 into the hole), whose mirror is
    # then MLS from the inside nodes next to it
    out = np.flatnonzero(~domain.contains(mirror))
    if (domain.distance_to_boundary(mirror[out]) > MIRROR_SLACK * lattice.spacing).any():
        raise NumericalError("a wall ghost of the narrow band mirrors to a point outside the "
                             "domain: a feature of the domain is thinner than two band "
                             "stencils; use a finer narrow_band.spacing")
    cell = bilinear_rows(lattice, mirror)
    corners_inside = lattice.inside[cell.indices].reshape(-1, 4).all(axis=1)
    near = np.flatnonzero(~corners_inside)
    if not len(near):
        return cell
    inside_ids = np.flatnonzero(lattice.inside)
    interp = build_interpolants(MIRROR_FAMILY, mirror[near], lattice.points(inside_ids),
                                MIRROR_H * lattice.spacing)
    mls = sp.csr_matrix((interp.N, inside_ids[interp.indices], interp.indptr),
                        shape=(len(near), lattice.size))
    place = sp.csr_matrix((np.ones(len(near)), (near, np.arange(len(near)))),
                          shape=(len(ghosts), len(near)))
    return (sp.diags(corners_inside.astype(float)) @ cell + place @ mls).tocsr()


# --------------------------------------------------------------------------- index sets


@dataclass(frozen=True)
class BandSets:
    """The index sets of one band (flat lattice ids, ascending) and the active set's
    distance to its own edge (``edge_distance``, lattice units, on the crop ``window``)."""

    active: np.ndarray
    coefficient: np.ndarray
    watch: np.ndarray
    edge_distance: np.ndarray  # (ny * nx,) distance from each node to the nearest inactive
    new: np.ndarray  # active ids that were not active in the previous band


def interface_mask(psi2d: np.ndarray, tol: float) -> np.ndarray:
    """psi in (tol, 1 - tol), or a 0.5 crossing to a 4-neighbour (in 3D, of a key grid
    ``(nz, ny, nx)``: a 6-neighbour)."""
    mask = (psi2d > tol) & (psi2d < 1.0 - tol)
    solid = psi2d >= 0.5
    for axis in range(psi2d.ndim):
        change = np.diff(solid, axis=axis)
        lo = [slice(None)] * psi2d.ndim
        hi = [slice(None)] * psi2d.ndim
        lo[axis], hi[axis] = slice(0, -1), slice(1, None)
        mask[tuple(lo)] |= change
        mask[tuple(hi)] |= change
    return mask


def band_sets(lattice: Lattice, psi: np.ndarray, tol: float, half_width_cells: float,
              margin_cells: float, halo_cells: float,
              previous: np.ndarray | None = None) -> BandSets:
    """The band around psi's interface (module docstring); ``*_cells`` in lattice spacings.
    Only inside nodes are interface or active; the coefficient halo may reach wall ghosts.
    The band's edge is where active nodes meet inactive inside ones: a wall is no edge (the
    ghosts continue psi past it), so a band at a wall neither shrinks its margin nor
    rebuilds for it."""
    shape = (lattice.ny, lattice.nx)
    inside = lattice.inside.reshape(shape)
    interface = interface_mask(psi.reshape(shape), tol) & inside
    if not interface.any():
        raise NumericalError("the narrow band found no interface: psi has no value in "
                             f"(narrow_band.tol, 1 - narrow_band.tol) = ({tol:g}, {1 - tol:g})")
    # work on the interface's bounding box grown by everything the sets reach
    grow = int(math.ceil(half_width_cells + halo_cells)) + 2
    rows, cols = np.nonzero(interface)
    r0, r1 = max(rows.min() - grow, 0), min(rows.max() + grow + 1, shape[0])
    c0, c1 = max(cols.min() - grow, 0), min(cols.max() + grow + 1, shape[1])
    crop = interface[r0:r1, c0:c1]
    crop_inside = inside[r0:r1, c0:c1]
    active = (ndimage.distance_transform_edt(~crop) <= half_width_cells) & crop_inside
    # every node an active node's stencil reads (the stencil is a disk of halo_cells)
    coefficient = ndimage.distance_transform_edt(~active) <= halo_cells * (1.0 + 1e-10)
    # a False frame: the crop's border is an edge only where the crop meets the key grid's
    # padding, which lies past the ghost layer, farther than any margin
    edge = ndimage.distance_transform_edt(np.pad(active | ~crop_inside, 1))[1:-1, 1:-1]
    watch = active & (edge <= margin_cells)
    full_edge = np.zeros(shape)
    full_edge[r0:r1, c0:c1] = edge

    def ids(mask):
        r, c = np.nonzero(mask)
        return np.sort((r + r0) * lattice.nx + (c + c0)).astype(np.int64)

    active_ids = ids(active)
    new = active_ids if previous is None else np.setdiff1d(active_ids, previous,
                                                           assume_unique=True)
    return BandSets(active_ids, ids(coefficient), ids(watch), full_edge.ravel(), new)


def check_reach(lattice: Lattice, sets: BandSets, offsets: np.ndarray) -> None:
    """Every node a coefficient node's stencil reads holds psi (inside, or a wall ghost): by
    construction of the ghost layer; checked, since a miss would read a stale value."""
    read = (sets.coefficient[:, None] + offsets[None, :]).ravel()
    if read.min() < 0 or read.max() >= lattice.size or not lattice.valued[read].all():
        raise NumericalError("the narrow band's stencils read lattice nodes past its wall "
                             "ghost layer (a bug: the layer is two stencil radii deep)")


def ghost_rows(lattice: Lattice, active: np.ndarray) -> tuple[np.ndarray, sp.csr_matrix]:
    """The wall ghosts that depend on an active node (only those change when the band
    steps): their ids and their rows of ``ghost_map``."""
    gm = lattice.ghost_map
    if not gm.shape[0]:
        return lattice.ghost_ids, gm
    mask = np.zeros(lattice.size, bool)
    mask[active] = True
    touched = np.logical_or.reduceat(mask[gm.indices], gm.indptr[:-1])
    rows = np.flatnonzero(touched)
    return lattice.ghost_ids[rows], gm[rows].tocsr()


@dataclass(frozen=True)
class FineHeatSets:
    """What U on the band (``narrow_band.fine_heat``) needs of one band besides its active
    nodes: the ``ring`` of inside nodes that the active nodes' stencils and wall mirrors read
    but that are not stepped (U there comes from the domain particles by Eq. 34 each heat
    step: the band's boundary values), and the wall ghosts the active stencils read
    (``ghost_ids``, with their rows ``ghost_matrix`` of the lattice's mirror map)."""

    ring: np.ndarray
    ghost_ids: np.ndarray
    ghost_matrix: sp.csr_matrix


def fine_heat_sets(lattice: Lattice, sets: BandSets) -> FineHeatSets:
    """The :class:`FineHeatSets` of the band ``sets``."""
    gm = lattice.ghost_map
    read = np.zeros(lattice.size, bool)
    read[sets.coefficient] = True
    rows = np.flatnonzero(read[lattice.ghost_ids]) if gm.shape[0] else np.zeros(0, np.int64)
    ghost_matrix = gm[rows].tocsr() if gm.shape[0] else gm
    read[ghost_matrix.indices] = True
    read &= lattice.inside
    read[sets.active] = False
    return FineHeatSets(np.flatnonzero(read), lattice.ghost_ids[rows], ghost_matrix)


def band_margin(lattice: Lattice, psi: np.ndarray, sets: BandSets) -> float:
    """Smallest distance from the psi = 0.5 isocontour to the active set's edge: over the
    inside nodes next to a 0.5 crossing, the distance to the nearest inactive inside node
    (0: the contour left the band)."""
    shape = (lattice.ny, lattice.nx)
    crossing = interface_mask(psi.reshape(shape), 0.5) & lattice.inside.reshape(shape)
    edge = sets.edge_distance.reshape(shape)
    if not crossing.any():
        return math.nan
    return float(edge[crossing].min() * lattice.spacing)


def bilinear_rows(lattice: Lattice, x: np.ndarray) -> sp.csr_matrix:
    """psi at points ``x`` from the key grid by bilinear interpolation (a sparse matrix)."""
    s = (x - lattice.origin) / lattice.spacing
    i0 = np.clip(np.floor(s[:, 0]).astype(np.int64), 0, lattice.nx - 2)
    j0 = np.clip(np.floor(s[:, 1]).astype(np.int64), 0, lattice.ny - 2)
    fx, fy = s[:, 0] - i0, s[:, 1] - j0
    cols = np.column_stack([j0 * lattice.nx + i0, j0 * lattice.nx + i0 + 1,
                            (j0 + 1) * lattice.nx + i0, (j0 + 1) * lattice.nx + i0 + 1])
    vals = np.column_stack([(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy])
    rows = np.repeat(np.arange(len(x)), 4)
    return sp.csr_matrix((vals.ravel(), (rows, cols.ravel())), shape=(len(x), lattice.size))
