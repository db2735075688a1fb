import numpy as np
import pytest
from scipy.spatial import cKDTree

from sphpf.neighbors import CellGrid, radius_neighbors


@pytest.mark.parametrize("dim,n_points,radius", [(1, 300, 0.02), (2, 400, 0.11), (3, 500, 0.3)])
def test_csr_matches_brute_force(dim, n_points, radius):
    rng = np.random.default_rng(1)
    points = rng.uniform(0, 1, (n_points, dim))
    centers = rng.uniform(0, 1, (50, dim))
    indptr, indices = radius_neighbors(centers, points, radius)
    distance = np.linalg.norm(centers[:, None, :] - points[None, :, :], axis=2)
    for i in range(len(centers)):
        row = indices[indptr[i]:indptr[i + 1]]
        np.testing.assert_array_equal(row, np.flatnonzero(distance[i] <= radius))


def test_dense_clusters_grow_k_until_no_row_is_full():
    rng = np.random.default_rng(4)
    sparse = rng.uniform(0, 1, (300, 2))
    cluster = 0.5 + rng.normal(0, 0.01, (400, 2))  # far denser than the sample suggests
    points = np.vstack([sparse, cluster])
    indptr, indices = radius_neighbors(points, points, 0.05)
    expected = cKDTree(points).query_ball_point(points, 0.05, return_sorted=True)
    for i, row in enumerate(expected):
        np.testing.assert_array_equal(indices[indptr[i]:indptr[i + 1]], row)


def test_self_pairs_kept_and_rows_sorted():
    points = np.random.default_rng(2).uniform(0, 1, (200, 3))
    indptr, indices = radius_neighbors(points, points, 0.2)
    for i in range(len(points)):
        row = indices[indptr[i]:indptr[i + 1]]
        assert i in row
        assert np.all(np.diff(row) > 0)


@pytest.mark.parametrize("size,distance", [(0.05, 0.0499), (0.05, 0.05), (0.03, 0.11),
                                           (0.2, 0.01)])
def test_cell_grid_near_holds_every_point_within_the_distance(size, distance):
    """CellGrid.near: ascending ids, a superset of the brute-force ball of every query point
    (query points off the grid too), and no point of a cell beyond its reach."""
    rng = np.random.default_rng(7)
    points = rng.uniform(0, 1, (2000, 2))
    grid = CellGrid(points, size)
    queries = rng.uniform(-0.1, 1.1, (15, 2))
    near = grid.near(queries, distance)
    assert np.all(np.diff(near) > 0)
    gap = np.linalg.norm(points[:, None, :] - queries[None, :, :], axis=2).min(axis=1)
    assert np.isin(np.flatnonzero(gap <= distance), near).all()
    reach = int(np.floor(distance / size * (1 + 1e-9))) + 1
    assert gap[near].max() <= np.sqrt(2) * (reach + 1) * size
