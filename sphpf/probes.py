"""Measurements of a particle field by meshfree interpolation (Eq. 34): psi along the
growth directions of a seed (tip distances) and the psi = 0.5 isocontour on a fine grid."""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from sphpf.approx import build_interpolants
from sphpf.diagnostics import isocontour, last_crossing, scattered_on_grid

#: the rays' MLS-S4 support radius, in the points' spacings
RAY_H = 2.5


class RayProbe:
    """psi along the preferred growth directions of one seed, by meshfree interpolation
    (Eq. 34) from the domain particles: interpolants built once, a sparse product per record."""

    def __init__(self, domain, x: np.ndarray, spacing: float, centre, theta0: float, mode: int):
        self.centre = np.asarray(centre, dtype=float)
        self.directions = theta0 + 2.0 * np.pi * np.arange(mode) / mode
        extent = float(np.max(domain.bbox[1] - domain.bbox[0]))
        self.r = np.arange(0.0, 2.0 * extent, 0.25 * spacing)
        rays, self.lengths = [], []
        for phi in self.directions:
            ray = self.centre + self.r[:, None] * np.array([math.cos(phi), math.sin(phi)])
            inside = domain.contains(ray)
            n_inside = int(np.argmin(inside)) if not inside.all() else len(ray)
            self.lengths.append(n_inside)
            rays.append(ray[:n_inside])
        points = np.vstack(rays)
        interp = build_interpolants("mls_s4", points, x, RAY_H * spacing)
        self.matrix = sp.csr_matrix((interp.N, interp.indices, interp.indptr),
                                    shape=(len(points), len(x)))
        self.offsets = np.r_[0, np.cumsum(self.lengths)]

    def tips(self, psi: np.ndarray) -> np.ndarray:
        """Tip distance of every arm: the last psi = 0.5 crossing along its ray."""
        values = self.matrix @ psi
        return np.array([
            last_crossing(self.r[:n], values[a:b]) if n > 1 else math.nan
            for n, a, b in zip(self.lengths, self.offsets[:-1], self.offsets[1:], strict=True)
        ])


def final_contour(x: np.ndarray, psi: np.ndarray, domain, spacing: float) -> np.ndarray:
    """Vertices of the psi = 0.5 isocontour, lines separated by NaN rows."""
    grid_x = np.arange(domain.bbox[0, 0], domain.bbox[1, 0] + 1e-12, 0.5 * spacing)
    grid_y = np.arange(domain.bbox[0, 1], domain.bbox[1, 1] + 1e-12, 0.5 * spacing)
    values = scattered_on_grid(x, psi, grid_x, grid_y)
    lines = isocontour(np.nan_to_num(values, nan=0.0), grid_x, grid_y)
    if not lines:
        return np.empty((0, 2))
    return np.vstack([np.vstack([line, [np.nan, np.nan]]) for line in lines])[:-1]
