"""The Gauss band's cloud (paper section 3, Fig. 7 c-d): the refinement particles are the
physical Gauss points of the triangles (tetrahedra in 3D) of the mesh whose vertices are the
domain particles (``particles=mesh``), of the rule of degree ``narrow_band.gauss_degree``
(:data:`GAUSS_DEGREES`: points per cell), each with its Gauss weight as volume; with the
paper's shared domain particles (``narrow_band.coupling=shared``) the mesh vertices too, one
quadrature rule over both; plus wall ghosts, the image ``2 p - x`` of every point within
two stencil radii of a wall (``p`` its foot point on the wall), valued as its parent (the
even extension across the wall's tangent: zero flux, as the domain particles' image
ghosts). At a convex corner the quadrant beyond it gets no ghost. In 3D the walls are the
axis planes of a box or the octant (:data:`sphpf.geometry.solids.AXIS_PLANE_DOMAINS`) and
the ghosts are the whole mirror group's: a point near walls of several axes has its image
across each of them and across each pair and triple (the corner's images, so that a seed at
the octant's corner sees its eight mirror copies, as the domain particles' mirror ghosts
do). ``narrow_band.spacing``
picks the degree by the mean spacings (:func:`mean_spacings`, :func:`pick_degree`). The
band's index sets and stencil rows over the cloud: :mod:`sphpf.discretization.gauss_band`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from sphpf import ConfigError
from sphpf.geometry.curves import closest_on_polylines
from sphpf.geometry.solids import AXIS_PLANE_DOMAINS
from sphpf.particles import lumped_volume, refinement_particles

#: gmsh's triangle rules "Gauss<degree>" with positive weights, and their points per
#: triangle (degree 3's rule has a negative weight: no volume)
GAUSS_DEGREES = {1: 1, 2: 3, 4: 6, 5: 7, 6: 12}
#: the same for gmsh's tetrahedron rules (degrees 3, 4, 7 and 8 have a negative weight)
GAUSS_DEGREES_3D = {1: 1, 2: 4, 5: 14, 6: 24}
#: ``narrow_band.spacing`` picks the degree whose mean spacing is within this fraction of it
SPACING_MATCH = 0.1


def degrees(dim: int) -> dict[int, int]:
    """The Gauss rules the band takes in ``dim`` dimensions: degree -> points per cell."""
    return GAUSS_DEGREES_3D if dim == 3 else GAUSS_DEGREES


def _cells(mesh) -> np.ndarray:
    return mesh.tetrahedra if mesh.dim == 3 else mesh.triangles


def mean_spacings(mesh, vertices: bool = False) -> dict[int, float]:
    """Each degree's mean spacing on ``mesh``: ``(measure / points)^(1/d)`` (a lattice's
    spacing at the same density; :func:`sphpf.particles.refinement_particles`'
    ``spacing``), the points being the Gauss points, and with ``vertices`` the mesh vertices
    too (the paper's shared domain particles, ``narrow_band.coupling=shared``)."""
    count = len(_cells(mesh))
    extra = len(mesh.nodes) if vertices else 0
    if mesh.dim == 3:
        volume = float(lumped_volume(mesh).sum())
        return {d: (volume / (count * p + extra)) ** (1.0 / 3.0)
                for d, p in GAUSS_DEGREES_3D.items()}
    a, b, c = (mesh.nodes[mesh.triangles[:, k]] for k in range(3))
    u, v = b - a, c - a
    area = 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]).sum()
    return {d: math.sqrt(area / (count * p + extra)) for d, p in GAUSS_DEGREES.items()}


def pick_degree(mesh, spacing: float | None, degree: int, vertices: bool = False) -> int:
    """``narrow_band.gauss_degree`` when ``narrow_band.spacing`` is null, else the degree
    whose mean spacing (:func:`mean_spacings`, with the vertices where ``vertices``) is
    within :data:`SPACING_MATCH` of it (refused, listing both couplings' spacings, if none
    is)."""
    if spacing is None:
        return degree
    available = mean_spacings(mesh, vertices)
    close = {d: abs(s / spacing - 1.0) for d, s in available.items()
             if abs(s / spacing - 1.0) <= SPACING_MATCH}
    if not close:
        def listed(table):
            return ", ".join(f"{s:.4g} (degree {d})" for d, s in table.items())
        raise ConfigError(
            f"narrow_band.spacing = {spacing!r} is not allowed with narrow_band.refinement="
            f"gauss: on this mesh (size {mesh.mesh_size:g}) the band's mean spacings are "
            f"{listed(mean_spacings(mesh))} (the Gauss points, narrow_band.coupling="
            f"transfer) and {listed(mean_spacings(mesh, True))} (the Gauss points and the "
            "vertices, narrow_band.coupling=shared); set one of them with its coupling, or "
            "null and narrow_band.gauss_degree")
    return min(close, key=close.get)


@dataclass(frozen=True)
class GaussCloud:
    """The refinement particles and their wall ghosts: ``x[:n]`` the band's points (volume:
    their quadrature weights), ``x[n:]`` the ghosts, ghost ``k`` valued as cloud point
    ``ghost_parent[k]``; ``spacing`` the mean spacing, ``degree`` the rule's. The last
    ``vertices`` of the points are the mesh vertices (the shared domain particles: domain
    particle ``k`` is cloud point ``vertex_start + k``), none without them."""

    x: np.ndarray
    volume: np.ndarray
    n: int
    ghost_parent: np.ndarray
    spacing: float
    degree: int
    vertices: int = 0

    @property
    def vertex_start(self) -> int:
        return self.n - self.vertices

    @property
    def size(self) -> int:
        return len(self.x)

    @property
    def ghost_ids(self) -> np.ndarray:
        return np.arange(self.n, self.size, dtype=np.int64)

    def ghost_map(self) -> sp.csr_matrix:
        """``psi[ghost_ids] = ghost_map @ psi``: each ghost its parent's value."""
        count = len(self.ghost_parent)
        return sp.csr_matrix((np.ones(count), (np.arange(count), self.ghost_parent)),
                             shape=(count, self.size))

    def points(self, ids=None) -> np.ndarray:
        return self.x if ids is None else self.x[np.asarray(ids)]

    def parent_of(self, ids: np.ndarray) -> np.ndarray:
        """Each id, a ghost's as its parent's."""
        ids = np.asarray(ids)
        return np.where(ids < self.n, ids, self.ghost_parent[np.maximum(ids - self.n, 0)])


def make_cloud(mesh, domain, degree: int, reach: float, vertices: bool = False) -> GaussCloud:
    """The Gauss points of ``mesh`` at ``degree`` (with ``vertices``: then the mesh
    vertices, the paper's shared domain particles) with ghosts out to ``reach`` past the
    walls (module docstring)."""
    allowed = degrees(mesh.dim)
    if degree not in allowed:
        raise ConfigError(f"narrow_band.gauss_degree = {degree!r} is not allowed: one of "
                          f"{', '.join(map(str, allowed))} in {mesh.dim}D (the other rules "
                          "have a negative weight)")
    cloud = refinement_particles(mesh, degree)
    x, volume, spacing = cloud.x, cloud.volume, float(cloud.spacing)
    count = 0
    if vertices:
        # one rule over both kinds of point: each cell's Gauss weights times (d+1)/(d+2)
        # and 1/(d+2) of the lumped volume at each vertex. At degree 1 (the centroid) this
        # is the simplex's exact rule of degree 2 (a triangle: vertices A/12, centroid 3A/4,
        # integrating lambda_1^2 to A/6 and lambda_1 lambda_2 to A/12; a tetrahedron:
        # vertices V/20, centroid 4V/5, giving V/10 and V/20); at higher degrees a positive
        # rule of degree 1. Sums to the measure either way.
        count = len(mesh.nodes)
        x = np.vstack([x, mesh.nodes])
        dim = mesh.dim
        volume = np.concatenate([(dim + 1) / (dim + 2) * volume,
                                 1.0 / (dim + 2) * lumped_volume(mesh)])
        spacing = mean_spacings(mesh, True)[degree]
    if mesh.dim == 3:
        image, parent = mirror_ghosts(x, domain, reach)
        return GaussCloud(np.vstack([x, image]), np.concatenate([volume, volume[parent]]),
                          len(x), parent, spacing, int(degree), count)
    close = domain.distance_to_boundary(x) < reach
    # a vertex on the wall is its own image: no ghost (one would sit on it, a repeated
    # point in its neighbours' stencils)
    if count:
        close[len(cloud.x) + mesh.boundary_nodes] = False
    near = np.flatnonzero(close)
    image = 2.0 * closest_on_polylines(x[near], domain.boundary) - x[near]
    # an image inside the domain (a feature thinner than the reach) would double a point
    outside = ~domain.contains(image)
    parent = near[outside]
    return GaussCloud(np.vstack([x, image[outside]]),
                      np.concatenate([volume, volume[parent]]), len(x),
                      parent.astype(np.int64), spacing, int(degree), count)


def mirror_ghosts(x: np.ndarray, domain, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """``(images, parents)``: the mirror images of the points ``x`` within ``reach`` of the
    axis-plane walls of a 3D box or octant (module docstring), each across every non-empty
    set of the walls near it, one per axis (a point on a wall is its own image there)."""
    if domain.name not in AXIS_PLANE_DOMAINS:
        raise ConfigError(f"geometry = {domain.name!r} is not allowed with narrow_band."
                          f"refinement=gauss in 3D: one of {list(AXIS_PLANE_DOMAINS)} (walls "
                          "that are axis planes: the ghosts are mirror images)")
    lower, upper = (np.asarray(corner, dtype=float) for corner in domain.bbox)
    if np.any(upper - lower <= 2.0 * reach):
        raise ConfigError(f"the box {(upper - lower).tolist()} is too thin for the Gauss band's "
                          f"ghosts: each edge must exceed two ghost depths ({2 * reach:.4g})")
    tolerance = 1e-9 * float(np.max(upper - lower))
    below, above = x - lower, upper - x
    # each axis's wall near the point (its mirror coordinate), NaN where none is
    wall = np.where((below > tolerance) & (below < reach), lower,
                    np.where((above > tolerance) & (above < reach), upper, np.nan))
    images, parents = [], []
    for axes in range(1, 8):  # the non-empty sets of the three axes, as bits
        chosen = [k for k in range(3) if axes >> k & 1]
        ids = np.flatnonzero(np.all(np.isfinite(wall[:, chosen]), axis=1))
        image = x[ids].copy()
        image[:, chosen] = 2.0 * wall[ids][:, chosen] - image[:, chosen]
        images.append(image)
        parents.append(ids)
    parent = np.concatenate(parents).astype(np.int64)
    order = np.argsort(parent, kind="stable")  # the ghosts by parent: near neighbours close
    return np.vstack(images)[order], parent[order]
