"""The integrators (``solver.integrator``, :mod:`sphpf.integrators`): their observed order in
dt on a reduced seed run, the latent heat's balance on the band for the whole step, and a
stop request resumed to the uninterrupted run bit for bit with each; and the whole-square
PFHub loops, which checkpoint through the driver now, stopped and resumed."""

import math
import os
import signal

import numpy as np
import pytest
from conftest import composed

from sphpf import RunInterrupted
from sphpf.integrators import ORDER, SHU_OSHER
from sphpf.io import load
from sphpf.runner import run

T_END = 0.02
# a tanh seed (smooth initial data) in the 1.2 box; bulk_tolerance 0: the snap of values
# within it of a well does not depend smoothly on dt and would floor the differences
SEED = ["scene=seed", "geometry.length=1.2", "particles.spacing=0.04", "kernel=mls_s4",
        "scene.width=0.0141", f"t_end={T_END}", "output.every=100000", "output.plot=false"]


def final(tmp_path, *overrides):
    ds = load(run(composed(*SEED, *overrides), tmp_path))
    assert ds.attrs["status"] == "completed" and float(ds.t[-1]) == pytest.approx(T_END)
    return float(ds.tip_distance[-1]), float(ds.solid_fraction[-1])


def observed_orders(tmp_path, integrator, steps, *overrides) -> list[float]:
    """log2 of the ratio of successive differences at dt = T_END / (steps, 2 steps, 4 steps)
    (the space error cancels), for the tip and the solid fraction."""
    q = [final(tmp_path / f"{integrator}-{n}", f"solver.integrator={integrator}",
               f"dt={T_END / (n * steps)!r}", *overrides) for n in (1, 2, 4)]
    return [math.log2(abs(a[k] - b[k]) / abs(b[k] - c[k])) for k in (0, 1)
            for a, b, c in [q]]


# measured (one run): euler 0.98 / 0.94, ssprk2 2.59 / 2.69, ssprk3 3.25 / 3.09 (tip / solid)
@pytest.mark.parametrize("integrator", sorted(SHU_OSHER))
def test_the_particles_observed_order_is_the_integrators(integrator, tmp_path):
    tip, solid = observed_orders(tmp_path, integrator, 100, "narrow_band=off",
                                 "solver.bulk_tolerance=0")
    assert min(tip, solid) >= ORDER[integrator] - 0.1, (tip, solid)


@pytest.mark.slow  # 3 grid runs at 3 stages a step (20-50 s); the particles' runs are default
def test_the_grids_ssprk3_is_third_order(tmp_path):  # measured 2.99 / 3.00
    tip, solid = observed_orders(tmp_path, "ssprk3", 200, "solver=fd",
                                 "particles.spacing=0.02")
    assert min(tip, solid) >= 2.8, (tip, solid)


# U on the band sub-cycles at a count that changes with dt (2 substeps at dt 1e-4, 1 at
# 5e-5): with it off each stage is one Euler step of the band. Measured 2.3 / 3.4.
@pytest.mark.slow  # 3 band runs at 3 stages a step (20-70 s)
def test_the_bands_ssprk3_is_above_second_order(tmp_path):
    tip, solid = observed_orders(tmp_path, "ssprk3", 200, "narrow_band=dendrite",
                                 "narrow_band.spacing=0.02", "narrow_band.fine_heat=false")
    assert min(tip, solid) >= 2.2, (tip, solid)


@pytest.mark.parametrize("integrator", ["ssprk2", "ssprk3"])
def test_the_band_releases_the_latent_heat_it_gains_for_the_whole_step(integrator, tmp_path):
    ds = load(run(composed(*SEED, "narrow_band=dendrite", "narrow_band.spacing=0.02",
                           f"solver.integrator={integrator}", "output.every=20"), tmp_path))
    assert ds.attrs["integrator"] == integrator
    released = ds.latent_released.values
    gained = 1.8 * (ds.band_solid.values - ds.band_solid.values[0])  # K sum_b V_b dpsi_b
    assert np.abs(released - gained).max() < 1e-10 * released[-1]
    # and the domain particles received it, up to the heat operator's drift of the mean
    # (non-symmetric weights at the walls): -1.10e-4 of it with euler, -1.16e-4 with both
    assert abs(ds.heat_gained.values[-1] - released[-1]) < 2e-4 * released[-1]


STOP_AT = 23  # a step between records and checkpoints


def stop_once(monkeypatch, cls):
    """Send this process a SIGTERM once the stepper has taken STOP_AT steps."""
    advance = cls.advance

    def advance_then_stop(self, *args):
        advance(self, *args)
        if self.steps == STOP_AT:
            os.kill(os.getpid(), signal.SIGTERM)

    monkeypatch.setattr(cls, "advance", advance_then_stop)


def assert_stop_resumes(tmp_path, monkeypatch, method: str, overrides: list, names):
    """A run stopped by a SIGTERM at STOP_AT resumes (``resume=true``) to the uninterrupted
    run, ``names`` equal bit for bit."""
    from sphpf.steppers import METHODS

    reference = load(run(composed(*overrides), tmp_path / "reference"))
    with monkeypatch.context() as patch:
        stop_once(patch, METHODS[method])
        with pytest.raises(RunInterrupted, match=f"interrupted at step {STOP_AT} "):
            run(composed(*overrides), tmp_path / "stopped")
    resumed = load(run(composed(*overrides, "resume=true"), tmp_path / "stopped"))
    assert resumed.attrs["resumed_from_step"] == STOP_AT
    for name in names:
        assert np.array_equal(resumed[name].values, reference[name].values, equal_nan=True), \
            name


METHOD = {"particles": ["narrow_band=off"],
          "band": ["narrow_band=dendrite", "narrow_band.spacing=0.02"],
          "grid": ["solver=fd", "particles.spacing=0.02"]}


@pytest.mark.parametrize("integrator", ["ssprk2", "ssprk3"])
@pytest.mark.parametrize("method", sorted(METHOD))
def test_a_stop_request_resumes_to_the_uninterrupted_run(method, integrator, tmp_path,
                                                         monkeypatch):
    overrides = [*SEED, *METHOD[method], f"solver.integrator={integrator}", "output.every=10",
                 "output.checkpoint_every=10", "steps=40"]
    assert_stop_resumes(tmp_path, monkeypatch, method, overrides,
                        ("solid_fraction", "tip_distance_arm", "psi", "T", "step", "t"))


PFHUB = ["scene=pfhub_bm3", "kernel=mls_s4", "geometry.length=24", "steps=60",
         "output.every=10", "output.checkpoint_every=10", "output.plot=false",
         "narrow_band=off"]


@pytest.mark.parametrize("method,extra", [("particles", ["particles.spacing=0.8"]),
                                          ("grid", ["solver=fd", "particles.spacing=0.8"])])
def test_the_whole_square_benchmark_stops_and_resumes(method, extra, tmp_path, monkeypatch):
    """PFHub benchmark 3 on the whole square (Karma-Rappel on the particles or the grid)
    checkpoints through the driver as every loop does, and resumes bit for bit."""
    assert_stop_resumes(tmp_path, monkeypatch, method, [*PFHUB, *extra],
                        ("solid_area", "free_energy", "tip_phi05", "psi", "T", "step"))


@pytest.mark.parametrize("steps,whole", [
    ((1e-4, 1, 1, 2), (5e-5, 1, 1, 1)),  # the default job: U's 2 substeps a psi step
    ((0.08, 2, 1, 2), (0.04, 1, 1, 1)),  # kr_steady_tip: psi twice a heat step, U twice
    ((0.09, 1, 3, 0), (0.03, 1, 1, 0)),  # heat substeps, no U on the band
    ((0.05, 1, 1, 0), (0.05, 1, 1, 0))])  # nothing sub-cycled: unchanged
def test_an_ssp_stage_on_the_band_sub_cycles_nothing(steps, whole):
    """(dt_psi, psi substeps, heat substeps, U substeps) -> one Euler step of every field a
    stage, at the shortest of the sub-steps (each under its own bound as before)."""
    from sphpf.steppers.band import whole_stages

    got = whole_stages(*steps)
    assert got[1:] == whole[1:] and got[0] == pytest.approx(whole[0], rel=1e-15)


def test_ssprk2_on_the_band_steps_the_whole_system_each_stage(tmp_path):
    ds = load(run(composed(*SEED, "narrow_band=dendrite", "narrow_band.spacing=0.02",
                           "solver.integrator=ssprk2", "t_end=0.002"), tmp_path))
    euler = load(run(composed(*SEED, "narrow_band=dendrite", "narrow_band.spacing=0.02",
                              "t_end=0.002"), tmp_path / "euler"))
    assert euler.attrs["fine_heat_substeps"] == 2  # Euler keeps U's sub-cycling
    assert (ds.attrs["fine_heat_substeps"], ds.attrs["band_substeps"],
            ds.attrs["heat_substeps"]) == (1, 1, 1)
    assert ds.attrs["band_dt_psi"] == pytest.approx(euler.attrs["band_dt_psi"] / 2, rel=1e-12)
