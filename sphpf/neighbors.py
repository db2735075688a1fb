"""Fixed-radius neighbour search as CSR arrays (``indptr``, ``indices``).

Row ``i`` lists the support points of center ``i``: ``indices[indptr[i]:indptr[i+1]]``,
sorted ascending so that sums over a row are reproducible.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

_MISSING = np.iinfo(np.int64).max


def radius_neighbors(
    centers: np.ndarray, points: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """Points within ``radius`` of each center (inclusive, self pairs kept).

    Uses scipy's cKDTree as a k-nearest query capped at ``radius`` (vectorized and
    parallel, unlike ``query_ball_point``'s Python lists); ``k`` starts from the largest
    count in a sample of centers and doubles until no row is full.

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
    # A hair above the radius: lattice neighbours exactly on the circle are kept on every
    # platform instead of depending on the last bit of the distance.
    cap = radius * (1.0 + 1e-10)
    tree = cKDTree(points)
    sample = centers[:: max(1, len(centers) // 2000)]
    k = int(tree.query_ball_point(sample, cap, return_length=True).max(initial=0)) + 4
    while True:
        k = min(k, len(points))
        distance, index = tree.query(centers, k=k, distance_upper_bound=cap, workers=-1)
        distance = distance.reshape(len(centers), -1)
        index = index.reshape(len(centers), -1)
        if k == len(points) or not np.isfinite(distance[:, -1]).any():
            break
        k *= 2
    found = np.isfinite(distance)
    index = np.where(found, index, _MISSING)
    index.sort(axis=1)
    indptr = np.zeros(len(centers) + 1, dtype=np.int64)
    np.cumsum(found.sum(axis=1), out=indptr[1:])
    return indptr, index[index != _MISSING].astype(np.int64)
