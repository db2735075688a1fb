import numpy as np
import scipy.sparse as sp

from sphpf.stability import forward_euler_report


def test_bound_of_the_dirichlet_neumann_second_difference():
    """Tridiagonal (1, -2, 1)/dx^2 with a Dirichlet end and a mirrored Neumann end has the
    eigenvalues -4/dx^2 sin^2((2k-1) pi / (4n)), k = 1..n (n unknowns)."""
    n, dx = 40, 0.5
    lower = np.ones(n - 1)
    lower[-1] = 2.0
    matrix = sp.diags([lower, -2 * np.ones(n), np.ones(n - 1)], [-1, 0, 1]) / dx**2
    lam = -4 / dx**2 * np.sin((2 * np.arange(1, n + 1) - 1) * np.pi / (4 * n)) ** 2
    report = forward_euler_report(matrix.tocsr())
    assert not report.growing
    assert np.isclose(report.dt_max, np.min(-2 / lam))
    assert np.isclose(report.spectral_radius, np.abs(lam).max())


def test_growing_mode_is_reported():
    matrix = sp.diags([-2.0, -1.0, 1e-3])
    report = forward_euler_report(matrix)
    assert report.growing and "grow at any dt" in report.describe()
    assert np.isclose(report.dt_max, 1.0)


def test_arpack_path_agrees_with_dense():
    n, dx = 4500, 1.0
    matrix = sp.diags([np.ones(n - 1), -2 * np.ones(n), np.ones(n - 1)], [-1, 0, 1]) / dx**2
    report = forward_euler_report(matrix.tocsr())
    assert report.method == "arpack"
    lam_min = -4 * np.sin(n * np.pi / (2 * (n + 1))) ** 2
    assert np.isclose(report.dt_max, -2 / lam_min, rtol=1e-6)
