"""Samplers of 3D fields along rays, for the 3D scenes' tips (:mod:`sphpf.scenes.seed3d`):
triquadratic interpolation of cells and lattice nodes (the grid, the lattice particles, the
lattice band's key grid) and MLS-S4 rows over the Gauss band's cloud; the last psi = 0.5
crossing along a ray from the seed's centre to the box's edge."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from sphpf.approx import build_interpolants
from sphpf.diagnostics import Sampler, last_crossing
from sphpf.probes import RAY_H


def padded_grid_sampler(padded: np.ndarray, lower: np.ndarray, dx: float) -> Sampler:
    """Triquadratic (3-point Lagrange per axis) interpolation of a 3D cell field with one
    mirrored ghost layer, ``padded[k, j, i]`` at ``lower + (i - 1/2, j - 1/2, k - 1/2) dx``.

    Each point takes the three nodes nearest along each axis, so on a mirror face (a
    symmetry plane, half a cell from the first cells) it reads the even wall value
    ``(9 f_1 - f_2) / 8`` (second order: exact for ``a + b s^2``), as the octant's tips do.
    Points must lie in the cells' box (the ghosts' centres are its outer limit).
    """
    lower = np.asarray(lower, dtype=float)
    limits = np.array(padded.shape[::-1]) - 3  # the largest first node per axis (x, y, z)

    def sample(points: np.ndarray) -> np.ndarray:
        s = (np.asarray(points, dtype=float) - lower) / dx + 0.5  # padded index coordinate
        first = np.clip(np.floor(s - 0.5).astype(int), 0, limits)
        t = s - first  # in [0.5, 1.5] inside: the nodes sit at 0, 1, 2
        weights = np.stack([0.5 * (t - 1.0) * (t - 2.0), -t * (t - 2.0), 0.5 * t * (t - 1.0)])
        values = np.zeros(len(s))
        for c in range(3):
            for b in range(3):
                for a in range(3):
                    values += (weights[a, :, 0] * weights[b, :, 1] * weights[c, :, 2]
                               * padded[first[:, 2] + c, first[:, 1] + b, first[:, 0] + a])
        return values

    return sample


def node_grid_sampler(grid: np.ndarray, lower: np.ndarray, spacing: float) -> Sampler:
    """:func:`padded_grid_sampler` of a field on lattice nodes ``grid[k, j, i]`` at ``lower +
    (i, j, k) spacing`` (a node on every wall): its ghost layer the even mirror across each
    wall (``f_{-1} = f_1``, as the particles' and the band's mirror ghosts), so that a point
    on a wall reads its node's value and between nodes the triquadratic of the nearest
    three per axis (the cells' sampler, half a spacing shifted)."""
    return padded_grid_sampler(np.pad(grid, 1, mode="reflect"), lower - 0.5 * spacing,
                               spacing)


def lattice_sampler(x: np.ndarray, values: np.ndarray, lower: np.ndarray,
                    spacing: float) -> Sampler:
    """:func:`node_grid_sampler` of the lattice particles' ``values`` at ``x``."""
    keys = np.rint((x - lower) / spacing).astype(np.int64)
    grid = np.full(tuple(keys.max(axis=0)[::-1] + 1), np.nan)
    grid[keys[:, 2], keys[:, 1], keys[:, 0]] = values
    return node_grid_sampler(grid, lower, spacing)


def band_sampler(lattice, psi: np.ndarray) -> tuple[Sampler, np.ndarray]:
    """:func:`node_grid_sampler` of the 3D band's key grid (its inside nodes, the last
    values of those the band has left) and the box ``[lower, upper]``."""
    pad, (cx, cy, cz) = lattice.pad, lattice.cells
    grid = psi.reshape(lattice.shape)[pad:pad + cz + 1, pad:pad + cy + 1, pad:pad + cx + 1]
    lower = lattice.origin + pad * lattice.spacing
    return (node_grid_sampler(grid, lower, lattice.spacing),
            np.array([lower, lower + lattice.cells * lattice.spacing]))


def ray_tip_3d(sampler: Sampler, centre: np.ndarray, direction: np.ndarray,
               bounds: np.ndarray, dr: float, level: float = 0.5) -> float:
    """The last ``level`` crossing (:func:`last_crossing`) along ``centre + r direction``
    (a unit vector) sampled every ``dr`` to the edge of the box ``bounds = [lower, upper]``."""
    centre = np.asarray(centre, dtype=float)
    r = ray_samples(centre, direction, bounds, dr)
    return last_crossing(r, sampler(centre + r[:, None] * direction), level)


def ray_samples(centre: np.ndarray, direction: np.ndarray, bounds: np.ndarray,
                dr: float) -> np.ndarray:
    """The distances ``r`` from ``centre`` along ``direction``, about ``dr`` apart, from 0
    to the edge of the box ``bounds``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        reach = np.where(direction > 1e-15, (bounds[1] - centre) / direction,
                         np.where(direction < -1e-15, (bounds[0] - centre) / direction,
                                  np.inf))
    length = float(max(reach.min(), 0.0))
    return np.linspace(0.0, length, max(int(np.ceil(length / dr)), 1) + 1)


def cloud_rows(cloud, points: np.ndarray) -> sp.csr_matrix:
    """MLS-S4 rows at ``points`` over the cloud and its mirror ghosts (:data:`sphpf.probes.
    RAY_H` mean spacings): ``rows @ psi`` reads the Gauss band's field there."""
    interp = build_interpolants("mls_s4", points, cloud.x, RAY_H * cloud.spacing)
    return sp.csr_matrix((interp.N, interp.indices, interp.indptr),
                         shape=(len(points), cloud.size))


def cloud_ray(cloud, centre: np.ndarray, direction: np.ndarray,
              bounds: np.ndarray) -> tuple[np.ndarray, sp.csr_matrix]:
    """``(r, rows)``: the samples ``centre + r direction`` every quarter of the cloud's mean
    spacing to the edge of the box ``bounds``, and their :func:`cloud_rows`."""
    r = ray_samples(centre, direction, bounds, 0.25 * cloud.spacing)
    return r, cloud_rows(cloud, centre + r[:, None] * direction)


def grid_axis(lower: float, upper: float, spacing: float) -> np.ndarray:
    """The nodes ``lower + spacing i`` up to ``upper``."""
    return lower + spacing * np.arange(int(np.floor((upper - lower) / spacing
                                                    * (1 + 1e-9))) + 1)


def cloud_grid_rows(cloud, axes: list[np.ndarray]) -> sp.csr_matrix:
    """:func:`cloud_rows` at the nodes of the grid ``axes`` (one coordinate array per axis,
    ``ij`` order, flattened C-wise)."""
    return cloud_rows(cloud, np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
                      .reshape(-1, len(axes)))


def cloud_on_grid(cloud, psi: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                  spacing: float) -> np.ndarray:
    """The cloud's ``psi`` (its points and mirror ghosts) by MLS-S4 rows on the nodes
    ``lower + spacing (i, j, k)`` up to ``upper``, as ``[ix, iy, iz]`` (float32): the Gauss
    band's last psi on a grid, for the figure and the VTI export (its points are not one)."""
    axes = [grid_axis(lower[k], upper[k], spacing) for k in range(3)]
    return (cloud_grid_rows(cloud, axes) @ psi).reshape([len(a) for a in axes]) \
        .astype(np.float32)
