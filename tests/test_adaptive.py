"""``dt=adaptive`` (:class:`sphpf.integrators.AdaptiveClock`): the embedded pairs' error
estimates against their closed forms on a linear ODE, the controller against the ODE's exact
solution, and on a reduced seed run: records at the fixed run's times, the end time hit,
the error following the tolerance, the refusals, and a stop request resumed bit for bit."""

import math

import numpy as np
import pytest
from conftest import composed
from test_integrators import SEED, assert_stop_resumes

from sphpf import ConfigError
from sphpf.integrators import (
    AdaptiveClock,
    Stages,
    rkl2_coefficients,
    rkl2_stages,
    ssp_step,
)
from sphpf.io import load
from sphpf.runner import run, validate


def linear_stages(rate: float, u: np.ndarray, steps: list) -> Stages:
    """u' = rate u as a stepper: each Euler stage ``u += dt rate u``."""
    dt = [math.nan]

    def euler():
        u[:] += dt[0] * rate * u
        steps.append(dt[0])

    return Stages(euler, lambda: [u], lambda: None, lambda value: dt.__setitem__(0, value))


@pytest.mark.parametrize("name,high,low", [
    # the stability polynomials R(z) of the step and of its embedded method
    ("ssprk2", lambda z: 1 + z + z**2 / 2, lambda z: 1 + z),
    ("ssprk3", lambda z: 1 + z + z**2 / 2 + z**3 / 6, lambda z: 1 + z + z**2 / 2)])
def test_the_embedded_estimate_is_the_difference_of_the_two_polynomials(name, high, low):
    z = -0.3
    u = np.array([1.0, -2.0])
    stages = linear_stages(1.0, u, [])
    stages.set_dt(z)
    start = [u.copy()]
    estimate = ssp_step(name, stages, start)
    assert u == pytest.approx(high(z) * start[0], rel=1e-14)
    assert estimate == pytest.approx(abs(high(z) - low(z)) * 2.0, rel=1e-12)


@pytest.mark.parametrize("name", ["ssprk2", "ssprk3"])
def test_the_controller_meets_the_exact_solution_and_lands_on_the_stops(name):
    """u' = -50 u to t = 0.2 (u(0.2) = e^-10) from a cap of 0.02 (z = -1, stable), stops at
    0.05, 0.1, ..., 0.2: the first trial is rejected, every stop is hit exactly, and a 10x
    smaller tolerance cuts the final error by about 10x (the error per step is what is
    controlled)."""
    errors = []
    for tolerance in (1e-4, 1e-5):
        u, steps = np.array([1.0]), []
        clock = AdaptiveClock(name, tolerance, dt_max=0.02)
        stages = linear_stages(-50.0, u, steps)
        for stop in (0.05, 0.1, 0.15, 0.2):
            while clock.t < stop:
                clock.step(stages, stop)
            assert clock.t == stop
        assert clock.rejected >= 1 and clock.largest <= 0.02
        errors.append(abs(u[0] - math.exp(-10.0)))
    assert errors[1] < errors[0] / 4, errors


SHORT = "t_end=0.006"  # 60-140 steps


def final(tmp_path, *overrides):
    ds = load(run(composed(*SEED, "narrow_band=off", SHORT, *overrides), tmp_path))
    assert ds.attrs["status"] == "completed"
    return ds


def test_an_adaptive_run_records_at_the_fixed_runs_times_and_ends_at_t_end(tmp_path):
    fixed = final(tmp_path / "fixed", "solver.integrator=ssprk2", "output.every=20")
    adaptive = final(tmp_path / "adaptive", "solver.integrator=ssprk2", "dt=adaptive",
                     "output.every=20")
    times = fixed.t.values
    assert len(times) >= 3 and times[-1] > 0.006  # the fixed step's last passes the end
    assert np.array_equal(adaptive.t.values[:-1], times[:-1])
    assert adaptive.t.values[-1] == 0.006
    assert adaptive.attrs["dt_mode"] == "adaptive"
    assert adaptive.attrs["accepted_steps"] == adaptive.step.values[-1]
    assert adaptive.attrs["dt_largest"] <= float(fixed.dt) * (1 + 1e-12)


def test_the_adaptive_error_follows_the_tolerance(tmp_path):
    """The tip and solid fraction at t = 0.006 against ssprk3 at a quarter of the fixed
    step (its time error is below 1e-7 there: the order test): a 10x smaller tolerance takes
    more steps and brings both closer."""
    reference = final(tmp_path / "reference", "solver.integrator=ssprk3", "dt=2e-5",
                      "solver.bulk_tolerance=0")
    errors, steps = [], []
    for tolerance in (1e-3, 1e-4):
        ds = final(tmp_path / f"{tolerance}", "solver.integrator=ssprk2", "dt=adaptive",
                   f"solver.tolerance={tolerance}", "solver.bulk_tolerance=0")
        errors.append([abs(float(ds[name][-1]) - float(reference[name][-1]))
                       for name in ("tip_distance", "solid_fraction")])
        steps.append(int(ds.step[-1]))
    print(f"tolerance 1e-3, 1e-4: steps {steps}, |tip|, |solid| errors {errors}")
    assert steps[1] > steps[0]
    assert all(b < a / 2 for a, b in zip(*errors, strict=True)), errors


@pytest.mark.parametrize("overrides,key", [
    (["dt=adaptive"], "solver.integrator"),  # euler has no embedded pair
    (["dt=adaptive", "solver.integrator=ssprk2", "solver.tolerance=0"], "solver.tolerance"),
    (["dt=adaptive", "solver.integrator=ssprk3", "steps=10", "t_end=null"], "steps"),
    (["dt=fast"], "dt")])
def test_adaptive_refusals_name_the_key(overrides, key):
    with pytest.raises(ConfigError, match=key):
        validate(composed(*SEED, *overrides))


@pytest.mark.parametrize("method", ["particles", "band"])
def test_an_adaptive_run_stopped_and_resumed_takes_the_same_steps(method, tmp_path,
                                                                   monkeypatch):
    extra = {"particles": ["narrow_band=off"],
             "band": ["narrow_band=dendrite", "narrow_band.spacing=0.02"]}[method]
    overrides = [*SEED, *extra, "solver.integrator=ssprk2", "dt=adaptive", "t_end=0.004",
                 "output.every=10", "output.checkpoint_every=10"]
    assert_stop_resumes(tmp_path, monkeypatch, method, overrides,
                        ("solid_fraction", "psi", "T", "step", "t"))


@pytest.mark.parametrize("stages", [2, 3, 6, 11])
def test_rkl2_is_second_order_and_stable_on_its_interval(stages):
    """The stability polynomial R(z) of RKL2's recursion on u' = z u (tau = 1): R = e^z to
    O(z^3), and |R| <= 1 on [-(s^2 + s - 2) / 2, 0], (s^2 + s - 2) / 4 times Euler's
    [-2, 0]."""
    def polynomial(z):
        y0 = 1.0
        rows = rkl2_coefficients(stages)
        previous, current = y0, y0 + rows[0][2] * z * y0
        for mu, nu, mu_tilde, gamma_tilde in rows[1:]:
            previous, current = current, (mu * current + nu * previous
                                          + (1 - mu - nu) * y0 + mu_tilde * z * current
                                          + gamma_tilde * z * y0)
        return current

    # the local error is O(z^3): halving z divides it by 8
    errors = [abs(polynomial(z) - math.exp(z)) for z in (-1e-2, -5e-3)]
    assert 6.0 < errors[0] / errors[1] < 10.0, errors
    edge = (stages**2 + stages - 2) / 2.0
    z = np.linspace(-edge, 0.0, 2001)
    assert max(abs(polynomial(value)) for value in z) <= 1.0 + 1e-12


@pytest.mark.parametrize("substeps,stages", [(2, 0), (5, 0), (6, 5), (9, 6), (10, 6)])
def test_rkl2_replaces_substeps_only_where_it_takes_fewer_operator_evaluations(substeps,
                                                                             stages):
    assert rkl2_stages(substeps) == stages
    if stages:
        assert (stages**2 + stages - 2) / 4 >= substeps > stages
