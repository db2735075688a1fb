"""Fixed-radius neighbour search as CSR arrays (``indptr``, ``indices``).

Row ``i`` lists the support points of center ``i``: ``indices[indptr[i]:indptr[i+1]]``,
sorted ascending so that sums over a row are reproducible.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from scipy.ndimage import maximum_filter1d
from scipy.spatial import cKDTree

_MISSING = np.iinfo(np.int64).max
#: a cell grid serving one reach takes cells this much wider than it: a reach just under a
#: whole number of cells, so :meth:`CellGrid.near` gathers no ring of cells more than needed
CELL_OVER_REACH = 1.001


def radius_neighbors(
    centers: np.ndarray, points: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """Points within ``radius`` of each center (inclusive, self pairs kept).

    Uses scipy's cKDTree as a k-nearest query capped at ``radius`` (vectorized and
    parallel, unlike ``query_ball_point``'s Python lists); ``k`` starts from the largest
    count in a sample of centers and doubles until no row is full. The query runs on the
    run's threads (``numba.get_num_threads()``, as the builders' chunks do), on one below
    ``PARALLEL_QUERY`` centers: a Gauss band rebuild's few hundred rows searched in
    3.8 ms of CPU and 5.6 ms of wall time on one thread, 5.9 and 21 ms on two of a loaded
    2-core machine (issue 28); the neighbours do not depend on the threads.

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
    indices : (nnz,) int32 when the points fit (fewer than 2^31), else int64

    The search runs over ``CHUNK`` centers at a time: its (chunk, k) distance and index
    arrays are scratch, so the peak memory is the result plus O(CHUNK k), not several
    (n, k) arrays (issue 10; each row is found independently, so the result is the same).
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
    index_type = np.int32 if len(points) < 2**31 else np.int64
    indptr = np.zeros(len(centers) + 1, dtype=np.int64)
    rows = []
    workers = numba.get_num_threads() if len(centers) >= PARALLEL_QUERY else 1
    for start in range(0, len(centers), CHUNK):
        row, k = _chunk_neighbors(tree, centers[start:start + CHUNK], cap, k, len(points),
                                  workers)
        indptr[start + 1:start + 1 + len(row[0])] = row[0]
        rows.append(row[1].astype(index_type))
    np.cumsum(indptr, out=indptr)
    return indptr, np.concatenate(rows) if rows else np.zeros(0, dtype=index_type)


CHUNK = 8192  # centers per k-nearest query (scratch: CHUNK x k distances and indices)
PARALLEL_QUERY = 4096  # fewer centers are searched on one thread (radius_neighbors)


def _chunk_neighbors(tree, centers, cap, k, n_points, workers):
    """Counts per center and the sorted neighbours of ``centers``; ``k`` doubles until no
    row is full (and is returned, so the next chunk starts from it)."""
    while True:
        k = min(k, n_points)
        distance, index = tree.query(centers, k=k, distance_upper_bound=cap, workers=workers)
        distance = distance.reshape(len(centers), -1)
        index = index.reshape(len(centers), -1)
        if k == n_points or not np.isfinite(distance[:, -1]).any():
            break
        k *= 2
    found = np.isfinite(distance)
    del distance
    index[~found] = _MISSING
    index.sort(axis=1)
    return (found.sum(axis=1), index[index != _MISSING]), k


class CellGrid:
    """Points binned into square cells of side ``size``, for the ids near a few points
    without a search over all of them: :meth:`near` gathers the cells within reach, so its
    cost follows the points it is asked about and the points it returns, plus one pass over
    the grid's cells (bytes, a few ten thousand of them for a band's reach in the disk of
    the default job); the Gauss band's rebuilds (issue 28): the rows of the points new to
    the band."""

    def __init__(self, points: np.ndarray, size: float):
        points = np.asarray(points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] not in (2, 3):
            raise ValueError("a cell grid bins (n, 2) or (n, 3) points")
        self.size = float(size)
        self.origin = points.min(axis=0)
        cell = np.floor((points - self.origin) / self.size).astype(np.int64)
        self.shape = cell.max(axis=0) + 1
        key = np.ravel_multi_index(tuple(cell.T), tuple(self.shape))
        self.order = np.argsort(key, kind="stable")  # point ids cell by cell
        self.start = np.searchsorted(key[self.order], np.arange(self.shape.prod() + 1))

    def near(self, points: np.ndarray, distance: float) -> np.ndarray:
        """Ascending ids of a superset of the points within ``distance`` of ``points``: every
        point of the cells up to ``floor(distance / size) + 1`` cells away in each axis
        (two points that close differ by at most that many cells): the cells of ``points``
        marked on the grid, the marks widened along each axis, the marked cells' points."""
        reach = int(math.floor(distance / self.size * (1.0 + 1e-9))) + 1
        cell = np.floor((np.asarray(points, dtype=np.float64) - self.origin) /
                        self.size).astype(np.int64)
        # a point off the grid reaches the grid's cells from the nearest border cell or less
        outside = np.any((cell < -reach) | (cell >= self.shape + reach), axis=1)
        cell = np.clip(cell[~outside], 0, self.shape - 1)
        marked = np.zeros(tuple(self.shape), np.uint8)
        marked[tuple(cell.T)] = 1
        for axis in range(cell.shape[1]):
            marked = maximum_filter1d(marked, 2 * reach + 1, axis=axis, mode="constant")
        keys = np.flatnonzero(marked)
        first, last = self.start[keys], self.start[keys + 1]
        counts = last - first
        slots = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        return np.sort(self.order[np.repeat(first, counts) + slots])
