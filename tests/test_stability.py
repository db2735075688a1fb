import numpy as np
import pytest
import scipy.sparse as sp

from sphpf.stability import (
    COARSEST_RESOLUTION,
    LARGEST_K,
    LARGEST_TOL,
    RESOLUTION,
    _arpack,
    dominant_ritz,
    forward_euler_report,
    screen_resolution,
    spectral_radius,
)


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
    # the fast path asks for ~0.1 % (module docstring), not full convergence
    assert np.isclose(report.dt_max, -2 / lam_min, rtol=1e-3)


def neumann_convection_diffusion(n: int, peclet: float) -> sp.csr_matrix:
    """1D second difference with upwinded convection, zero row sums (constants are
    conserved), non-symmetric: off-diagonals 1 - peclet (left) and 1 + peclet (right)."""
    left, right = np.full(n - 1, 1.0 - peclet), np.full(n - 1, 1.0 + peclet)
    matrix = sp.diags([left, right], [-1, 1]).tolil()
    matrix.setdiag(-np.asarray(matrix.sum(axis=1)).ravel())
    return matrix.tocsr()


def planted_operator(block: np.ndarray, shift: float = 0.0, seed: int = 0):
    """A 6,400 + len(block) unknown non-symmetric operator and its exact spectrum.

    ``K = A (x) I + I (x) B`` (A, B: 80-point convection-diffusion) is a 2D operator whose
    eigenvalues are the sums alpha_i + beta_j (each from a dense ``eigvals`` of 80 x 80);
    ``[[K, 0], [C, block]]`` adds the eigenvalues of ``block`` (coupled to K by a random
    sparse C, so its modes are not decoupled), and a random permutation hides where;
    ``shift`` moves K's spectrum (its constant mode to lambda = shift). Dense ``eigvals`` of
    the whole would take minutes; this spectrum is exact.
    """
    rng = np.random.default_rng(seed)
    a, b = neumann_convection_diffusion(80, 0.1), neumann_convection_diffusion(80, -0.2)
    eye = sp.identity(80)
    k = sp.kron(a, eye) + sp.kron(eye, b) + shift * sp.identity(80 * 80)
    m = len(block)
    coupling = sp.random(m, k.shape[0], density=5e-3, random_state=rng) * 4.0
    full = sp.bmat([[k, None], [coupling, sp.csr_matrix(block)]]).tocsr()
    order = rng.permutation(full.shape[0])
    spectrum = np.concatenate([
        np.add.outer(np.linalg.eigvals(a.toarray()), np.linalg.eigvals(b.toarray())).ravel()
        + shift,
        np.linalg.eigvals(block)])
    return full[order][:, order].tocsr(), spectrum


def dense_reference(spectrum: np.ndarray, growth_tolerance: float = 1e-9):
    radius = np.abs(spectrum).max()
    decaying = spectrum[spectrum.real < -growth_tolerance * radius]
    return (np.min(-2 * decaying.real / np.abs(decaying) ** 2), spectrum.real.max(),
            spectrum.real.max() > growth_tolerance * radius)


# 3 x 3 blocks (the radius is ~8): GROWING has a real mode at 2e-3 of the radius and a pair
# at 1e-3, well inside the spectrum's extent; DECAYING sits right of K's first smooth mode
# (-0.012) and left of its constant mode (0)
GROWING = np.array([[0.016, 0.5, 0.0], [0.0, 0.008, 0.3], [0.0, -0.3, 0.008]])
DECAYING = np.array([[-0.004, 0.5, 0.0], [0.0, -0.002, 0.05], [0.0, -0.05, -0.002]])


@pytest.mark.parametrize("block,shift", [
    (GROWING, 0.0),  # localized growing modes (as from a few bad rows)
    (DECAYING, 1e-3),  # a smooth mode growing at 1.3e-4 of the radius behind decaying ones
])
def test_fast_path_finds_planted_growing_modes(block, shift):
    matrix, spectrum = planted_operator(block, shift)
    dt_max, max_real, growing = dense_reference(spectrum)
    report = forward_euler_report(matrix)
    assert report.method == "arpack" and growing
    assert report.growing and "grow at any dt" in report.describe()
    assert report.max_real == pytest.approx(max_real, rel=1e-5)
    assert report.dt_max == pytest.approx(dt_max, rel=1e-2)
    assert report.spectral_radius == pytest.approx(np.abs(spectrum).max(), rel=1e-2)


def test_fast_path_certifies_an_operator_without_growing_modes():
    matrix, spectrum = planted_operator(DECAYING)
    dt_max, max_real, growing = dense_reference(spectrum)
    report = forward_euler_report(matrix)
    assert report.method == "arpack" and not growing
    assert report.growing == growing
    assert report.dt_max == pytest.approx(dt_max, rel=1e-2)
    # without growth nothing is refined: max_real is the screen's, good to a few resolutions
    # (here K's constant mode, lambda = 0, is missed: the block's -0.002 +- 0.05i is reported)
    assert 0 < report.resolution <= 1e-3 * report.spectral_radius
    assert abs(report.max_real - max_real) <= 5 * report.resolution


def test_a_runs_horizon_sizes_the_growth_screen():
    """With the run's horizon H the screen resolves 1 / H (within RESOLUTION and
    COARSEST_RESOLUTION of the radius): a smooth mode that grows e^3 over H is found by the
    coarser screen and converged; a long horizon keeps RESOLUTION."""
    growth = 4e-3  # K's constant mode moved to lambda = 4e-3 (radius ~8: 5e-4 of it)
    matrix, spectrum = planted_operator(DECAYING, growth)
    radius = np.abs(spectrum).max()
    horizon = 3.0 / growth
    report = forward_euler_report(matrix, horizon=horizon)
    assert report.resolution == pytest.approx(1.0 / horizon, rel=1e-2)  # 1.7e-4 of rho
    assert report.resolution > 1.5 * RESOLUTION * radius  # coarser than without a horizon
    assert report.growing and report.max_real == pytest.approx(growth, rel=1e-5)
    assert "growth screened to" in report.describe()
    long = forward_euler_report(matrix, horizon=1e9)
    assert long.resolution == pytest.approx(RESOLUTION * radius, rel=1e-2)
    assert long.growing and long.max_real == pytest.approx(growth, rel=1e-5)
    assert screen_resolution(radius, 1e-3) == COARSEST_RESOLUTION
    assert screen_resolution(radius, None) == RESOLUTION
    # a stored report serves a run whose screen may be as coarse or coarser, not finer
    assert report.resolves(horizon) and report.resolves(horizon / 2)
    assert not report.resolves(2 * horizon) and long.resolves(2 * horizon)


def test_a_warm_started_radius_is_the_cold_one_and_the_cold_one_unchanged():
    """dominant_ritz from no start is spectral_radius's radius bit for bit, and the Ritz
    values ARPACK gives without vectors; from the vector of a perturbed operator (its
    diagonal scaled, one row's by 1.3: a mode of its own) the radius is within 1e-3 of
    the dense one, as the cold one is."""
    rng = np.random.default_rng(3)
    n = 600
    lower = rng.uniform(0.5, 1.5, n - 1)
    upper = rng.uniform(0.5, 1.5, n - 1)
    matrix = sp.diags([lower, -(np.r_[lower, 0] + np.r_[0, upper]), upper], [-1, 0, 1]).tocsr()
    v0 = np.random.default_rng(0).standard_normal(n)
    values = _arpack(matrix, "LM", LARGEST_TOL, v0, k=LARGEST_K)
    radius, vector = dominant_ritz(matrix)
    assert radius == spectral_radius(matrix) == float(np.abs(values).max())
    scale = np.ones(n)
    scale[n // 3] = 1.3
    perturbed = (sp.diags(scale) @ matrix).tocsr()
    warm, _ = dominant_ritz(perturbed, vector + 0.1 * rng.standard_normal(n) / np.sqrt(n))
    dense = np.abs(np.linalg.eigvals(perturbed.toarray())).max()
    assert warm == pytest.approx(dense, rel=1e-3)
    assert spectral_radius(perturbed) == pytest.approx(dense, rel=1e-3)
