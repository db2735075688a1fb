"""Kobayashi's model and the finite-difference baseline against independent truths."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphpf.diagnostics import last_crossing
from sphpf.models import kobayashi
from sphpf.models.kobayashi import (
    KobayashiParams,
    anisotropy,
    driving_force,
    literal_heat_reading,
    reaction,
)
from sphpf.solvers import fd, fd_initial, fd_loop

# --- model --------------------------------------------------------------------------------


def test_defaults_are_the_papers_section_4_3():
    p = KobayashiParams()
    assert (p.tau, p.eps_bar, p.delta, p.mode, p.theta0) == (0.0003, 0.01, 0.02, 4, 0.0)
    assert (p.alpha, p.gamma0, p.latent_heat) == (0.9, 10.0, 1.8)
    assert (p.conductivity_liquid, p.conductivity_solid, p.T_melt) == (1.0, 1.0, 0.0)


@pytest.mark.parametrize(
    "name, value",
    [("tau", 0.0), ("eps_bar", -1.0), ("delta", 1.0), ("mode", 4.5), ("mode", 0),
     ("alpha", 1.0), ("gamma0", -1.0), ("latent_heat", -0.1), ("conductivity_solid", 0.0),
     ("tau", math.nan), ("mode", True)],
)  # fmt: skip
def test_invalid_parameter_names_its_field(name, value):
    with pytest.raises(ValueError, match=name):
        KobayashiParams(**{name: value})


def test_literal_reading_moves_K_onto_the_laplacian():
    p = literal_heat_reading(KobayashiParams(latent_heat=1.8))
    assert (p.latent_heat, p.conductivity_liquid, p.conductivity_solid) == (1.0, 1.8, 1.8)


@pytest.mark.parametrize("mode, theta0", [(4, 0.0), (4, 0.3), (6, -1.1)])
def test_anisotropy_derivative_matches_finite_differences(mode, theta0):
    eps_bar, delta, h = 0.01, 0.05, 1e-5
    for theta in np.linspace(-math.pi, math.pi, 17):
        eps, deps = anisotropy(theta, eps_bar, delta, float(mode), theta0)
        eps_plus, _ = anisotropy(theta + h, eps_bar, delta, float(mode), theta0)
        eps_minus, _ = anisotropy(theta - h, eps_bar, delta, float(mode), theta0)
        assert deps == pytest.approx((eps_plus - eps_minus) / (2 * h), rel=1e-7, abs=1e-12)
        assert eps == pytest.approx(eps_bar * (1 + delta * math.cos(mode * (theta - theta0))))
    # the largest eps lies along the preferred directions theta0 + 2 pi k / mode (Eq. 26)
    eps, deps = anisotropy(theta0 + 2 * math.pi / mode, eps_bar, delta, float(mode), theta0)
    assert eps == pytest.approx(eps_bar * (1 + delta)) and deps == pytest.approx(0.0, abs=1e-15)


def test_driving_force_and_reaction():
    alpha, gamma0 = 0.9, 10.0
    assert driving_force(1.0, alpha, gamma0, 1.0) == 0.0
    assert driving_force(0.0, alpha, gamma0, 1.0) == pytest.approx(alpha / math.pi * math.atan(10))
    assert driving_force(-1e9, alpha, gamma0, 1.0) < alpha / 2  # |m| < 1/2 keeps both wells
    m = 0.2
    for root in (0.0, 1.0, 0.5 - m):
        assert reaction(root, m) == pytest.approx(0.0, abs=1e-15)
    # reaction = -df/dpsi of Eq. 24
    psi, h = 0.37, 1e-6

    def f(p):
        return p**4 / 4 - (0.5 - m / 3) * p**3 + (0.25 - m / 2) * p**2

    assert reaction(psi, m) == pytest.approx(-(f(psi + h) - f(psi - h)) / (2 * h), rel=1e-7)


def test_model_fills_the_model_contract():
    assert kobayashi.FIELDS == ("psi", "T")
    limits = kobayashi.explicit_dt_limits(KobayashiParams(), 8.0 / 0.02**2, 1.0 / 0.02)
    feedback = 1.8 * 0.9 * 10.0 / (4 * math.pi * 0.0003)  # K alpha gamma0 / (4 pi tau)
    assert limits["heat"] == pytest.approx(2.0 / (8.0 / 0.02**2 + feedback))
    no_latent_heat = kobayashi.explicit_dt_limits(KobayashiParams(latent_heat=0.0),
                                                  8.0 / 0.02**2, 1.0 / 0.02)
    assert no_latent_heat["heat"] == pytest.approx(0.02**2 / 4)
    assert 0 < limits["phase_field"] < 0.3 * 0.02**2 / (4 * 0.0102**2)


# --- heat equation: exact decaying mode --------------------------------------------------


def _heat_mode_error(n: int, laplacian: int) -> float:
    """Max error of T against cos(pi x/L) cos(pi y/L) exp(-2 pi^2 t / L^2), L = 1, at t = 0.05."""
    L, t_end = 1.0, 0.05
    dx = L / n
    steps = round(t_end / (0.2 * dx**2))
    dt = t_end / steps
    grid = fd.Grid(n, n, dx)
    X, Y = np.meshgrid(grid.x, grid.y)
    T0 = np.cos(np.pi * X / L) * np.cos(np.pi * Y / L)
    # psi = 0 is a fixed point of Eq. 29, so only the heat equation evolves (k = k_l = 1);
    # a slow tau keeps the phase-field limit out of the way on the coarse grids
    params = KobayashiParams(tau=1.0)
    psi0 = np.zeros((n, n))
    result = fd_loop.run_fd(params, n, n, dx, dt, steps, laplacian, steps, psi0=psi0, T0=T0)
    assert np.all(result.psi == 0.0)
    exact = T0 * math.exp(-2 * np.pi**2 * t_end / L**2)
    return float(np.max(np.abs(result.T - exact)))


@pytest.mark.parametrize("laplacian", [5, 9])
def test_heat_step_converges_to_the_decaying_mode_at_second_order(laplacian):
    ns = np.array([16, 32, 64])
    errors = np.array([_heat_mode_error(n, laplacian) for n in ns])
    order = np.polyfit(np.log(1.0 / ns), np.log(errors), 1)[0]  # slope of log err vs log dx
    assert errors[-1] < 2e-4
    assert abs(order - 2.0) < 0.2, (errors, order)


@pytest.mark.parametrize("laplacian", [5, 9])
def test_heat_limit_is_sharp(laplacian):
    """Just below the stated limit a checkerboard decays; 5% above it grows."""
    n, dx = 32, 1.0 / 32
    params = KobayashiParams(latent_heat=0.0, tau=1.0)
    limit = fd.stable_dt(params, dx, laplacian)["heat"]
    T0 = np.random.default_rng(0).uniform(-1, 1, (n, n))
    psi0 = np.zeros((n, n))
    below = fd_loop.run_fd(params, n, n, dx, 0.99 * limit, 400, laplacian, 400, psi0=psi0, T0=T0)
    assert np.abs(below.T).max() < 1.0
    with pytest.raises(fd.BlowUpError, match="step"):
        fd_loop.run_fd(params, n, n, dx, 1.05 * limit, 400, laplacian, 400, psi0=psi0, T0=T0,
                  enforce_stable_dt=False)  # fmt: skip


def test_unstable_dt_is_refused_with_the_bound():
    params = KobayashiParams()
    # 2 / (rho + f), rho = 8 / dx^2 or 16 / (3 dx^2), f = 1.8 * 0.9 * 10 / (4 pi 3e-4) = 4297
    with pytest.raises(ValueError, match=r"8 k_max / dx\^2 \+ f\) \(f = 4297.* = 8\.23141e-05"):
        fd_loop.run_fd(params, 300, 300, 0.02, 1e-4, 10, laplacian=5)
    with pytest.raises(ValueError, match=r"16 k_max / \(3 dx\^2\) \+ f\) .* = 0\.00011344\d*"):
        fd.check_dt(params, 0.02, 1.2e-4, laplacian=9)
    fd.check_dt(params, 0.02, 1e-4, laplacian=9)  # the paper's case is stable with 9 points
    with pytest.raises(ValueError, match="phase-field limit"):
        fd.check_dt(KobayashiParams(tau=1e-6, latent_heat=0.0), 0.02, 1e-5, laplacian=9)
    with pytest.raises(ValueError, match="laplacian"):
        fd.stable_dt(params, 0.02, laplacian=7)


# --- phase field: flat interface ----------------------------------------------------------


def _flat_front(undercooling: float, steps: int, record: int):
    """A 1D Allen-Cahn profile, solid for x < 0.2, on a 160 x 3 strip; no latent heat."""
    eps_bar = 0.01
    params = KobayashiParams(
        eps_bar=eps_bar, delta=0.0, latent_heat=0.0, undercooling=undercooling,
        conductivity_liquid=1e-3, conductivity_solid=1e-3,
    )  # fmt: skip
    grid = fd.Grid(160, 3, 0.0025)
    width = math.sqrt(2) * eps_bar  # the stationary tanh profile's width
    psi0 = fd_initial.interface_profile(np.broadcast_to(grid.x - 0.2, (3, 160)), width)
    state = fd.new_state(psi0, np.full(psi0.shape, params.T_melt))
    dt = 0.5 * fd.stable_dt(params, grid.dx, 9)["dt_max"]
    positions, times = [], []
    for n in range(steps + 1):
        if n % record == 0:
            row = state.psi_interior[1]
            positions.append(last_crossing(grid.x, row, 0.5))
            times.append(state.t)
        if n < steps:
            fd.step(state, params, grid.dx, dt, 9)
    return params, psi0, state, np.array(times), np.array(positions)


def test_flat_interface_is_stationary_at_zero_driving_force():
    params, psi0, state, _, positions = _flat_front(0.0, 3000, 3000)
    assert state.t > 30 * params.tau  # many relaxation times
    # the discrete profile differs from the continuous tanh at O((dx / width)^2)
    assert np.max(np.abs(state.psi_interior - psi0)) < 1e-3
    assert abs(positions[-1] - 0.2) < 1e-9  # by the profile's symmetry about x = 0.2


def test_flat_interface_travels_at_the_allen_cahn_speed():
    # tau v = sqrt(2) eps m for tau dpsi/dt = eps^2 psi'' + psi (1 - psi) (psi - 1/2 + m)
    params, _, _, times, positions = _flat_front(0.02, 3000, 500)
    m = driving_force(params.T_melt, params.alpha, params.gamma0, kobayashi.T_EQ)
    speed = math.sqrt(2) * params.eps_bar * m / params.tau
    measured = np.polyfit(times[2:], positions[2:], 1)[0]
    assert measured == pytest.approx(speed, rel=0.01)


# --- fluxes through the walls -------------------------------------------------------------


def test_walls_pass_no_flux_of_psi_or_enthalpy():
    """One step of a field cut by every wall: psi changes only by the reaction, and
    T - latent_heat psi is conserved (zero flux of Eq. 29's whole flux and of heat)."""
    n, dx, dt = 40, 0.02, 1e-4
    params = KobayashiParams(theta0=0.3, conductivity_solid=0.5)
    grid = fd.Grid(n, n, dx)
    X, Y = np.meshgrid(grid.x, grid.y)
    psi0 = 0.5 + 0.45 * np.sin(7 * X + 1) * np.cos(5 * Y - 2)
    T0 = 0.3 * np.cos(4 * X) * np.sin(3 * Y + 1)
    state = fd.new_state(psi0, T0)
    fd.step(state, params, dx, dt, 9)
    m = params.alpha / np.pi * np.arctan(params.gamma0 * (kobayashi.T_EQ - T0))  # Eq. 25
    expected = dt / params.tau * np.sum(psi0 * (1 - psi0) * (psi0 - 0.5 + m))
    assert np.sum(state.psi_interior - psi0) == pytest.approx(expected, rel=1e-10)
    enthalpy0 = np.sum(T0 - params.latent_heat * psi0)
    enthalpy = np.sum(state.T_interior - params.latent_heat * state.psi_interior)
    assert enthalpy == pytest.approx(enthalpy0, abs=1e-11 * n * n)


# --- golden run ---------------------------------------------------------------------------


def test_golden_seed_run_grows_and_stays_four_fold_symmetric():
    params = KobayashiParams()
    result = fd_loop.run_fd(params, 60, 60, 0.02, 1e-4, 300, laplacian=9, record_every=100)
    assert result.completed and result.steps.tolist() == [0, 100, 200, 300]
    assert np.all(np.diff(result.solid_fraction) > 0)
    assert np.all(result.psi_min >= -0.1) and np.all(result.psi_max <= 1.1)
    assert np.all(np.isfinite(result.psi)) and np.all(np.isfinite(result.T))
    psi = result.psi
    for image in (psi[::-1, :], psi[:, ::-1], psi.T, np.rot90(psi)):
        assert np.max(np.abs(psi - image)) < 1e-10
    np.testing.assert_allclose(result.tip_arms[-1], result.tip_distance[-1], rtol=1e-10)
    # golden values of this code (2025-12, 9-point, 60 x 60, t = 0.03)
    assert result.solid_fraction[-1] == pytest.approx(0.36213709, rel=1e-6)
    assert result.tip_distance[-1] == pytest.approx(0.43462964, rel=1e-6)


def test_blow_up_guard_names_step_and_position():
    """The literal heat reading at dt = 1e-4 is over its 9-point limit: its T checkerboard
    grows, and the guard stops the run at a record step."""
    params = literal_heat_reading(KobayashiParams())
    with pytest.raises(ValueError, match="heat-equation limit"):
        fd_loop.run_fd(params, 60, 60, 0.02, 1e-4, 300)
    with pytest.raises(fd.BlowUpError, match=r"blow-up at step \d+ .* x = [\d.]+, y = [\d.]+"
                       ) as info:  # fmt: skip
        fd_loop.run_fd(params, 60, 60, 0.02, 1e-4, 300, record_every=25, enforce_stable_dt=False)
    assert info.value.step % 25 == 0 and not info.value.result.completed


def test_initial_conditions():
    x = y = (np.arange(50) + 0.5) * 0.02
    seed = fd_initial.circular_seed(x, y, (0.5, 0.5), 0.1)
    assert set(np.unique(seed)) == {0.0, 1.0}
    assert seed.sum() * 0.02**2 == pytest.approx(math.pi * 0.01, rel=0.1)
    two = fd_initial.multiple_seeds(x, y, [(0.3, 0.3), (0.7, 0.7)], 0.1)
    assert two.sum() == pytest.approx(2 * seed.sum())
    front = fd_initial.planar_front(x, y, 0.2, 0.03, seed=1)
    assert np.array_equal(front, fd_initial.planar_front(x, y, 0.2, 0.03, seed=1))
    solid_length = front.sum(axis=1) * 0.02
    assert np.all(np.abs(solid_length - 0.2) <= 0.03 + 0.02) and solid_length.std() > 0


# --- the paper's section 4.3 case -------------------------------------------------------------


def test_five_point_heat_step_on_its_limit_grows_a_checkerboard():
    """DESIGN note 7b: at dx = 0.02, dt = 1e-4 the 5-point heat step sits on its limit; forced
    past the refusal, the latent heat drives a checkerboard that the guard stops."""
    with pytest.raises(fd.BlowUpError, match="blow-up at step"):
        fd_loop.run_fd(KobayashiParams(), 300, 300, 0.02, 1e-4, 400, laplacian=5, record_every=50,
                  enforce_stable_dt=False)  # fmt: skip


@pytest.mark.slow
def test_section_4_3_grows_a_four_armed_dendrite_for_both_orientations():
    tips = {}
    for theta_deg in (0, 45):
        params = KobayashiParams(theta0=math.radians(theta_deg))
        result = fd_loop.run_fd(params, 300, 300, 0.02, 1e-4, 2000, laplacian=9, record_every=1000)
        assert result.completed and result.arm_count[-1] == 4
        tips[theta_deg] = result.tip_distance[-1]
    # tip at t = 0.2 (about 1.96) and the grid-orientation difference of the 9-point scheme
    assert 1.8 < tips[0] < 2.1
    assert abs(tips[45] - tips[0]) / tips[0] < 0.03
