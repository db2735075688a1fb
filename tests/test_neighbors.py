import numpy as np
import pytest
from scipy.spatial import cKDTree

from sphpf.neighbors import radius_neighbors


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
