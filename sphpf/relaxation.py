"""Relaxation of disordered particles (``particles.relax``), as SPH codes pack particles
before a run: a few iterations of short-range pair repulsion inside the domain.

Uniform random points leave voids and clusters: in a void a stencil is one-sided, in a cluster
two particles nearly coincide, and the Laplacian rows there carry weights many times their
diagonal, so the operator grows (on the disk at spacing 0.03, MLS-S4: max Re(lambda) = 2.2e3).
Each iteration moves every interior particle by

    dx_i = step * s * sum_j (1 - r_ij / R)^2 (x_i - x_j) / r_ij,     R = 1.5 s,

the displacement capped at a quarter spacing, which spreads clusters into voids (a discrete
gradient flow of a repulsive pair energy). Boundary particles stay on the curve; an interior
particle whose move would leave the domain or come closer to the wall than the interior
clearance stays where it was. The points stay random (no lattice is imposed): the relaxed
distribution is disordered but without near-coincident pairs.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from sphpf.geometry.domain import Domain

REACH = 1.5  # repulsion radius, in spacings
STEP = 0.2  # displacement per unit pair force, in spacings
MAX_MOVE = 0.25  # largest move of one iteration, in spacings


def relax(points: np.ndarray, movable: np.ndarray, domain: Domain, spacing: float,
          iterations: int, clearance: float) -> np.ndarray:
    """``points`` after ``iterations`` repulsion steps of the ``movable`` ones (module
    docstring); a moved point stays inside the domain, ``clearance`` spacings from its wall."""
    points = np.array(points, dtype=np.float64)
    reach = REACH * spacing
    for _ in range(iterations):
        pairs = cKDTree(points).query_pairs(reach, output_type="ndarray")
        first, second = pairs[:, 0], pairs[:, 1]
        offset = points[first] - points[second]
        distance = np.maximum(np.linalg.norm(offset, axis=1), 1e-12 * spacing)
        push = ((1.0 - distance / reach) ** 2 / distance)[:, None] * offset
        force = np.zeros_like(points)
        np.add.at(force, first, push)
        np.add.at(force, second, -push)
        move = STEP * spacing * force
        length = np.linalg.norm(move, axis=1)
        too_far = length > MAX_MOVE * spacing
        move[too_far] *= (MAX_MOVE * spacing / length[too_far])[:, None]
        candidates = np.flatnonzero(movable)
        moved = points[candidates] + move[candidates]
        stays_in = domain.contains(moved) & \
            (domain.distance_to_boundary(moved) >= clearance * spacing)
        points[candidates[stays_in]] = moved[stays_in]
    return points


def spacing_statistics(points: np.ndarray, spacing: float) -> dict[str, float]:
    """Nearest-neighbour distances in spacings: min, mean, standard deviation (a lattice
    has 1, 1, 0)."""
    distance = cKDTree(points).query(points, k=2)[0][:, 1] / spacing
    return {"nearest_min": float(distance.min()), "nearest_mean": float(distance.mean()),
            "nearest_std": float(distance.std())}
