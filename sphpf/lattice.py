"""Structured particle sets used by the scenes of the approximation study."""

from __future__ import annotations

import numpy as np


def square_lattice(
    lower: float, upper: float, n: int, jitter: float = 0.0, seed: int = 0
) -> np.ndarray:
    """``n x n`` particles on [lower, upper]^2, row-major, optionally jittered.

    ``jitter`` moves each interior particle by up to that fraction of the spacing in each
    coordinate (uniform, from ``seed``); boundary particles stay on the boundary.
    """
    line = np.linspace(lower, upper, n)
    x, y = np.meshgrid(line, line)
    points = np.column_stack([x.ravel(), y.ravel()])
    if jitter > 0.0:
        spacing = (upper - lower) / (n - 1)
        rng = np.random.default_rng(seed)
        shift = rng.uniform(-jitter, jitter, points.shape) * spacing
        on_edge = np.isclose(points, lower) | np.isclose(points, upper)
        shift[on_edge] = 0.0
        points = points + shift
    return points


def cube_lattice(lower: float, upper: float, n: int, jitter: float = 0.0,
                 seed: int = 0) -> np.ndarray:
    """``n^3`` particles on [lower, upper]^3 (x fastest), optionally jittered as
    :func:`square_lattice` (boundary coordinates stay on the boundary)."""
    line = np.linspace(lower, upper, n)
    z, y, x = np.meshgrid(line, line, line, indexing="ij")
    points = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    if jitter > 0.0:
        spacing = (upper - lower) / (n - 1)
        shift = np.random.default_rng(seed).uniform(-jitter, jitter, points.shape) * spacing
        shift[np.isclose(points, lower) | np.isclose(points, upper)] = 0.0
        points = points + shift
    return points
