"""Fixed-radius neighbour search as CSR arrays (``indptr``, ``indices``).

Row ``i`` lists the support points of center ``i``: ``indices[indptr[i]:indptr[i+1]]``,
sorted ascending so that sums over a row are reproducible.
"""

from __future__ import annotations

from itertools import chain

import numpy as np
from scipy.spatial import cKDTree


def radius_neighbors(
    centers: np.ndarray, points: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """Points within ``radius`` of each center (inclusive, self pairs kept).

    Parameters
    ----------
    centers : (n, d) array
        Where the interpolants are evaluated.
    points : (m, d) array
        Support points.
    radius : float
        Support radius in the same units as the coordinates.

    Returns
    -------
    indptr : (n + 1,) int64
    indices : (nnz,) int64
    """
    centers = np.ascontiguousarray(centers, dtype=np.float64)
    points = np.ascontiguousarray(points, dtype=np.float64)
    if centers.ndim != 2 or points.ndim != 2 or centers.shape[1] != points.shape[1]:
        raise ValueError("centers and points must be (n, d) arrays of the same dimension d")
    if not radius > 0:
        raise ValueError(f"support radius must be > 0, got {radius}")
    tree = cKDTree(points)
    # A hair above the radius: lattice neighbours exactly on the circle are kept on every
    # platform instead of depending on the last bit of the distance.
    rows = tree.query_ball_point(centers, radius * (1.0 + 1e-10), workers=-1, return_sorted=True)
    counts = np.fromiter((len(r) for r in rows), dtype=np.int64, count=len(rows))
    indptr = np.zeros(len(rows) + 1, dtype=np.int64)
    np.cumsum(counts, out=indptr[1:])
    indices = np.fromiter(chain.from_iterable(rows), dtype=np.int64, count=int(indptr[-1]))
    return indptr, indices
