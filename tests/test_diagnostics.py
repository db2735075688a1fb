"""Diagnostics against shapes whose answers are known exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphpf import diagnostics as dg

CENTRE = (1.0, 1.0)


def _grid(n: int = 200, length: float = 2.0):
    x = (np.arange(n) + 0.5) * length / n
    return x, x.copy()


def _profile(distance: np.ndarray, width: float = 0.02) -> np.ndarray:
    return 0.5 * (1.0 - np.tanh(distance / (2 * width)))


def _circle(x, y, radius):
    X, Y = np.meshgrid(x, y)
    return _profile(np.hypot(X - CENTRE[0], Y - CENTRE[1]) - radius)


def _square(x, y, half_width):
    X, Y = np.meshgrid(x, y)
    return _profile(np.maximum(np.abs(X - CENTRE[0]), np.abs(Y - CENTRE[1])) - half_width)


def test_solid_fraction_of_a_disc_and_of_weighted_cells():
    x, y = _grid(400)
    psi = _circle(x, y, 0.5)
    # the profile is a Fermi function of r - R with scale w = 0.02: its integral over the
    # plane is pi (R^2 + pi^2 w^2 / 3) (Sommerfeld), here over the 2 x 2 box
    exact = math.pi * (0.25 + math.pi**2 * 0.02**2 / 3) / 4
    assert dg.solid_fraction(psi, (x[1] - x[0]) ** 2) == pytest.approx(exact, rel=1e-6)
    psi = np.array([1.2, 0.5, -0.1])  # over- and undershoots are clipped
    assert dg.solid_fraction(psi, np.array([1.0, 2.0, 1.0])) == pytest.approx(2.0 / 4.0)


def test_last_crossing_interpolates_the_outermost_fall():
    r = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    assert dg.last_crossing(r, np.array([1.0, 0.8, 0.2, 0.0, 0.0, 0.0])) == pytest.approx(1.5)
    # two arms on one ray (side branch): the outermost fall counts
    assert dg.last_crossing(r, np.array([1.0, 0.0, 1.0, 1.0, 0.0, 0.0])) == pytest.approx(3.5)
    assert dg.last_crossing(r, np.array([1.0, 1.0, 0.6, 0.4, np.nan, 0.0])) == pytest.approx(2.5)
    assert dg.last_crossing(r, np.ones(6)) == 5.0  # solid to the end of the ray
    assert math.isnan(dg.last_crossing(r, np.zeros(6)))


@pytest.mark.parametrize("theta0", [0.0, 0.4, math.pi / 4])
def test_tip_distance_of_a_circle_is_its_radius(theta0):
    x, y = _grid()
    tip, arms = dg.tip_distance_grid(_circle(x, y, 0.6), x, y, CENTRE, theta0, 4)
    np.testing.assert_allclose(arms, 0.6, atol=2e-4)
    assert tip == pytest.approx(0.6, abs=2e-4)


def test_tip_distance_of_a_square_along_axes_and_diagonals():
    x, y = _grid()
    psi = _square(x, y, 0.5)
    _, arms = dg.tip_distance_grid(psi, x, y, CENTRE, 0.0, 4)
    np.testing.assert_allclose(arms, 0.5, atol=2e-4)
    _, arms = dg.tip_distance_grid(psi, x, y, CENTRE, math.pi / 4, 4)
    # bilinear sampling along the corner's kink (a ridge of max(|x|, |y|)) errs by ~dx / 3
    np.testing.assert_allclose(arms, 0.5 * math.sqrt(2), atol=4e-3)


def test_tip_distance_reports_each_arm():
    x, y = _grid()
    X, Y = np.meshgrid(x, y)
    # an ellipse: semi-axes 0.7 along x, 0.4 along y
    psi = _profile(np.hypot((X - 1) / 0.7, (Y - 1) / 0.4) * 0.4 - 0.4, 0.005)
    tip, arms = dg.tip_distance_grid(psi, x, y, CENTRE, 0.0, 4)
    np.testing.assert_allclose(arms, [0.7, 0.4, 0.7, 0.4], atol=2e-3)
    assert tip == pytest.approx(0.7, abs=2e-3)


def test_scattered_on_grid_is_the_scattered_sampler_on_the_grid():
    """The rasterized triangulation gives, at every grid point, the value matplotlib's point
    locator gives (scattered_sampler), nan outside the convex hull included; the grid
    overhangs the particles' hull on every side."""
    rng = np.random.default_rng(5)
    points = rng.uniform(0.0, 1.0, (3000, 2))
    values = np.sin(4 * points[:, 0]) * np.cos(3 * points[:, 1])
    x, y = np.linspace(-0.05, 1.05, 157), np.linspace(-0.1, 1.1, 131)
    expected = dg.sample_on_grid(dg.scattered_sampler(points, values), x, y)
    got = dg.scattered_on_grid(points, values, x, y)
    inside = np.isfinite(expected)
    assert 0.5 < inside.mean() < 0.95
    np.testing.assert_array_equal(np.isfinite(got), inside)
    np.testing.assert_allclose(got[inside], expected[inside], rtol=0, atol=1e-12)


def test_tip_distance_from_scattered_particles():
    rng = np.random.default_rng(3)
    points = rng.uniform(0.0, 2.0, (6000, 2))
    values = _profile(np.hypot(points[:, 0] - 1, points[:, 1] - 1) - 0.6, 0.05)
    sampler = dg.scattered_sampler(points, values)
    tip, arms = dg.tip_distance(sampler, CENTRE, 0.2, 6, r_max=1.5, dr=0.005)
    np.testing.assert_allclose(arms, 0.6, atol=5e-3)  # linear interpolation on ~0.03 spacing
    # scipy's LinearNDInterpolator is a sampler too, the same piecewise-linear field
    from scipy.interpolate import LinearNDInterpolator

    few = slice(0, 300)  # few points: its setup is slow under a threaded OpenBLAS
    scipy_sampler = LinearNDInterpolator(points[few], values[few])
    query = rng.uniform(0.2, 1.8, (200, 2))
    np.testing.assert_allclose(
        scipy_sampler(query), dg.scattered_sampler(points[few], values[few])(query), atol=1e-12
    )
    assert dg.tip_distance(scipy_sampler, CENTRE, 0.2, 6, 1.5, 0.005)[0] == pytest.approx(
        0.6, abs=0.05
    )
    # a callable sampler of the exact field gives the radius to the ray's resolution
    exact = dg.tip_distance(lambda p: _profile(np.hypot(p[:, 0] - 1, p[:, 1] - 1) - 0.6),
                            CENTRE, 0.0, 4, 1.0, 1e-3)  # fmt: skip
    np.testing.assert_allclose(exact[1], 0.6, atol=1e-6)


def test_isocontour_of_a_circle():
    x, y = _grid()
    lines = dg.isocontour(_circle(x, y, 0.6), x, y, 0.5)
    assert len(lines) == 1
    line = lines[0]
    np.testing.assert_allclose(line[0], line[-1])  # closed
    radius = np.hypot(line[:, 0] - 1, line[:, 1] - 1)
    np.testing.assert_allclose(radius, 0.6, atol=2e-4)


def _star(k: int, phase: float = 0.0, n: int = 2000) -> np.ndarray:
    angle = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = 0.5 * (1 + 0.3 * np.cos(k * (angle - phase)))
    return np.column_stack([CENTRE[0] + r * np.cos(angle), CENTRE[1] + r * np.sin(angle)])


@pytest.mark.parametrize("k", [4, 6])
@pytest.mark.parametrize("phase", [0.0, 0.3])
def test_arm_count_of_synthetic_contours(k, phase):
    assert dg.arm_count(_star(k, phase), CENTRE) == k


def test_arm_count_from_a_grid_contour_and_of_a_disc():
    x, y = _grid()
    X, Y = np.meshgrid(x, y)
    angle = np.arctan2(Y - 1, X - 1)
    psi = _profile(np.hypot(X - 1, Y - 1) - 0.5 * (1 + 0.3 * np.cos(6 * angle)))
    points = np.concatenate(dg.isocontour(psi, x, y))
    assert dg.arm_count(points, CENTRE) == 6
    assert dg.arm_count(_circle_points(), CENTRE) == 0
    # a square's corners stand out by 1 - 1/sqrt(2) = 0.29 of its radius: compact, not armed
    square = np.concatenate(dg.isocontour(_square(x, y, 0.5), x, y))
    assert dg.arm_count(square, CENTRE) == 0
    assert dg.arm_count(square, CENTRE, prominence=0.2) == 4


def _circle_points() -> np.ndarray:
    angle = np.linspace(0, 2 * np.pi, 500, endpoint=False)
    return np.column_stack([1 + 0.5 * np.cos(angle), 1 + 0.5 * np.sin(angle)])


def test_radius_profile_is_the_outer_envelope():
    inner = _circle_points() * 0.5 + 0.5  # radius 0.25 about (1, 1)
    outer = _circle_points()  # radius 0.5
    angle, r = dg.radius_profile(np.concatenate([inner, outer]), CENTRE, bins=90)
    assert len(angle) == 90
    np.testing.assert_allclose(r, 0.5, rtol=1e-12)


def test_tip_velocity_of_a_steady_tip():
    t = np.linspace(0, 1, 11)
    np.testing.assert_allclose(dg.tip_velocity(t, 0.1 + 3 * t), 3.0)


def test_prominent_peaks_are_scipys_find_peaks():
    """Against scipy.signal.find_peaks on periodic profiles with noise, rounded plateaus and
    several prominence thresholds (the arm counter's peak finder, issue 10)."""
    from scipy.signal import find_peaks

    rng = np.random.default_rng(4)
    angle = np.linspace(0, 2 * np.pi, 181)
    for trial in range(200):
        arms = rng.integers(0, 9)
        profile = 1 + rng.uniform(0, 1) * np.cos(arms * angle + rng.uniform(0, 6)) \
            + rng.normal(0, rng.choice([0.0, 0.02, 0.3]), angle.size)
        if trial % 3 == 0:
            profile = np.round(profile, 1)  # plateaus
        for fraction in (0.0, 0.05, 0.3, 0.6):
            minimum = fraction * profile.max()
            expected, _ = find_peaks(profile, prominence=minimum)
            np.testing.assert_array_equal(dg.prominent_peaks(profile, minimum), expected)
