import numpy as np

from sphpf.neighbors import radius_neighbors


def test_csr_matches_brute_force():
    rng = np.random.default_rng(1)
    points = rng.uniform(0, 1, (400, 2))
    centers = rng.uniform(0, 1, (50, 2))
    radius = 0.11
    indptr, indices = radius_neighbors(centers, points, radius)
    distance = np.linalg.norm(centers[:, None, :] - points[None, :, :], axis=2)
    for i in range(len(centers)):
        row = indices[indptr[i]:indptr[i + 1]]
        np.testing.assert_array_equal(row, np.flatnonzero(distance[i] <= radius))


def test_self_pairs_kept_and_rows_sorted():
    points = np.random.default_rng(2).uniform(0, 1, (200, 3))
    indptr, indices = radius_neighbors(points, points, 0.2)
    for i in range(len(points)):
        row = indices[indptr[i]:indptr[i + 1]]
        assert i in row
        assert np.all(np.diff(row) > 0)
