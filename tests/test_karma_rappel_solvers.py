"""Karma-Rappel (KR3)-(KR4) on both solvers against the 1D planar front, an independent truth:
phi = -tanh((x - x_f) / (sqrt 2 W0)) (solid +1 at x < x_f) with U = 0 is a steady solution
of (KR3) without anisotropy; with U = Delta < 0 the front advances into the liquid."""

import dataclasses
import math
from functools import cache

import numpy as np
import pytest
from conftest import composed

from sphpf import ConfigError
from sphpf.discretization.build import discretize
from sphpf.models.karma_rappel import KarmaRappelParams
from sphpf.solvers import fd
from sphpf.solvers.sph_pfm import Stepper, choose_dt, step_bounds

LENGTH, SPACING = 16.0, 0.4
FRONT = 7.13  # off every lattice line and off-centre: no symmetry pins the front
T_END = 5.0  # several tau0
DRIFT_TOLERANCE = 0.02  # W0: the steady front's phi = 0 may move by less than this


def front_position(x, phi):
    """The phi = 0 crossing along x (phi decreasing), by linear interpolation."""
    order = np.argsort(x)
    x, phi = x[order], phi[order]
    k = int(np.flatnonzero((phi[:-1] > 0) & (phi[1:] <= 0))[0])
    return float(x[k] + phi[k] / (phi[k] - phi[k + 1]) * (x[k + 1] - x[k]))


def planar(x, params):
    return -np.tanh((x - FRONT) / (math.sqrt(2.0) * params.W0))


def run_fd(params, t_end=T_END):
    nx, ny = int(round(LENGTH / SPACING)), 4
    grid = fd.Grid(nx, ny, SPACING)
    phi0 = np.broadcast_to(planar(grid.x, params), (ny, nx))
    state = fd.new_state(phi0, np.full((ny, nx), params.undercooling))
    dt = 0.9 * fd.stable_dt(params, SPACING, 9)["dt_max"]
    fd.check_dt(params, SPACING, dt, 9)
    for _ in range(int(round(t_end / dt))):
        fd.step(state, params, SPACING, dt, 9)
    phi = state.psi_interior
    assert np.all(np.isfinite(phi)) and np.abs(phi).max() < 1.1
    # planar: every row alike
    assert np.ptp(phi, axis=0).max() < 1e-12
    return front_position(grid.x, phi[1]), state.step * dt


@cache
def discretization():
    """The particles, operators and the spectrum report of their Laplacian (the costly part:
    computed once)."""
    config = composed("model=karma_rappel", f"geometry.length={LENGTH}",
                      f"particles.spacing={SPACING}", "kernel=mls_s4")
    disc = discretize(config, SPACING)
    return disc, disc.spectrum()


def run_particles(params, t_end=T_END):
    disc, report = discretization()
    x = disc.particles.x
    bounds = step_bounds(disc.ops, params, report)
    substeps = bounds.substeps_for("auto")
    dt = choose_dt("auto", bounds, 0.9, substeps)
    stepper = Stepper(disc.ops, params, planar(x[:, 0], params),
                      np.full(len(x), params.undercooling), dt, substeps=substeps)
    for _ in range(int(round(t_end / dt))):
        stepper.step()
    assert stepper.first_bad_particle() == -1
    phi = stepper.psi[: len(x)]
    # along the row nearest y = L / 2
    row = np.abs(x[:, 1] - x[np.argmin(np.abs(x[:, 1] - LENGTH / 2)), 1]) < 1e-9
    return front_position(x[row, 0], phi[row]), stepper.steps * dt


STEADY = KarmaRappelParams(eps4=0.0, undercooling=0.0)


@pytest.mark.parametrize("solver", [run_fd, run_particles], ids=["fd", "particles"])
def test_planar_front_at_melting_is_steady(solver):
    start = front_position(np.arange(0, LENGTH, 0.01), planar(np.arange(0, LENGTH, 0.01),
                                                                STEADY))
    assert start == pytest.approx(FRONT, abs=1e-4)
    position, t = solver(STEADY)
    assert t >= 0.99 * T_END
    assert abs(position - FRONT) < DRIFT_TOLERANCE * STEADY.W0


UNDERCOOLED = KarmaRappelParams(eps4=0.0, undercooling=-0.3)


@pytest.fixture(scope="module")
def advanced():
    return {"fd": run_fd(UNDERCOOLED)[0], "particles": run_particles(UNDERCOOLED)[0]}


def test_undercooled_front_advances_into_the_liquid(advanced):
    for position in advanced.values():
        assert position - FRONT > 1.0 * UNDERCOOLED.W0
    # the two discretizations agree on how far (2 % of the distance moved)
    moved = {k: v - FRONT for k, v in advanced.items()}
    assert moved["particles"] == pytest.approx(moved["fd"], rel=0.02)


def test_fd_refuses_a_dt_over_the_karma_rappel_bound_naming_it():
    limits = fd.stable_dt(KarmaRappelParams(), SPACING, 9)
    with pytest.raises(ConfigError, match="heat-equation limit .* D"):
        fd.check_dt(KarmaRappelParams(), SPACING, 1.01 * limits["heat"], 9)
    fd.check_dt(KarmaRappelParams(), SPACING, 0.99 * limits["dt_max"], 9)


def test_heat_substeps_follow_the_model():
    """Particle steps of dt with 3 heat substeps against the run at a third of the step
    (3 steps of dt / 3, no substeps), the reference: after 10 steps phi and U agree to the
    splitting's first-order error (measured 1.2 % and 0.9 % of their change; halving dt
    halves it: measured ratio 2.04 and 2.06), and the latent heat released is 1/2 the phi
    increment either way (KR4). A substep of the wrong length or latent share fails."""
    params = dataclasses.replace(UNDERCOOLED)
    disc, report = discretization()
    x = disc.particles.x
    n = len(x)
    bounds = step_bounds(disc.ops, params, report)
    phi0 = planar(x[:, 0], params)

    def pair(dt, steps):
        substepped = Stepper(disc.ops, params, phi0, np.full(n, -0.3), dt, substeps=3)
        third = Stepper(disc.ops, params, phi0, np.full(n, -0.3), dt / 3)
        for _ in range(steps):
            substepped.step()
            for _ in range(3):
                third.step()
        return substepped, third

    dt = 0.5 * bounds.limit(3)  # 1.5x the heat bound without substeps
    substepped, third = pair(dt, 10)
    differences = []
    for name, start in (("psi", phi0), ("T", -0.3)):
        ours, reference = getattr(substepped, name)[:n], getattr(third, name)[:n]
        difference = np.abs(ours - reference).max()
        assert difference < 0.02 * np.abs(reference - start).max(), name
        differences.append(difference)
    # first order in dt: the same pair at dt / 2 (20 steps) differs half as much
    half = pair(0.5 * dt, 20)
    for difference, name in zip(differences, ("psi", "T"), strict=True):
        smaller = np.abs(getattr(half[0], name)[:n] - getattr(half[1], name)[:n]).max()
        assert difference / smaller == pytest.approx(2.0, rel=0.2), name
    # the latent heat released is 1/2 the phi increment either way (KR4): the mean of U
    # changes by 1/2 the mean phi change (zero-flux walls: the Laplacian conserves it up to
    # its weights' quadrature)
    for stepper in (substepped, third):
        dU = np.average(stepper.T[:n] + 0.3, weights=disc.particles.volume)
        dphi = np.average(stepper.psi[:n] - phi0, weights=disc.particles.volume)
        assert dU == pytest.approx(0.5 * dphi, rel=1e-3)


def test_flat_bulk_rows_take_the_same_step_bit_for_bit(monkeypatch):
    """The bulk shortcut with phi's bulk values -1 and 1 (KR3's reaction vanishes there) is
    exact: against the same stepper with no bulk value, phi and U agree bit for bit after
    2 steps in which a third of the rows and more took the shortcut (the front's tails, cut
    at 0.95, spread over the stencil each step)."""
    from sphpf.solvers import sph_pfm

    disc, report = discretization()
    x = disc.particles.x
    params = UNDERCOOLED
    dt = choose_dt("auto", step_bounds(disc.ops, params, report))
    phi0 = planar(x[:, 0], params)
    phi0 = np.where(np.abs(phi0) > 0.95, np.sign(phi0), phi0)
    runs, level = {}, []
    for bulk in (sph_pfm.WELLS["karma_rappel"], (np.nan, np.nan)):
        monkeypatch.setitem(sph_pfm.WELLS, "karma_rappel", bulk)
        stepper = Stepper(disc.ops, params, phi0, np.full(len(x), -0.3), dt)
        for _ in range(2):
            stepper.step()
            level.append(stepper._level[: len(x)].mean())
        runs[bulk] = stepper
    shortcut, full = runs.values()
    assert min(level[:2]) > 0.3 and max(level[2:]) == 0.0
    np.testing.assert_array_equal(shortcut.psi, full.psi)
    np.testing.assert_array_equal(shortcut.T, full.T)
