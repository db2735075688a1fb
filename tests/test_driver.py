"""The one time loop (:mod:`sphpf.driver`): a probe added to a scene's list is one class and
one line, measured by every method it supports and self-described in the result; the
schedule; the stepper protocol of every registered method."""

import math

import numpy as np
import pytest
from conftest import composed

from sphpf import ConfigError
from sphpf.diagnostics import isocontour
from sphpf.driver import probes as P
from sphpf.driver.run import run_scene
from sphpf.driver.schedule import record_schedule
from sphpf.scenes import dendrite
from sphpf.scenes.seeding import seed_centres
from sphpf.steppers import METHODS, build

SEED = ["scene=seed", "geometry.length=1.2", "particles.spacing=0.04", "kernel=mls_s4",
        "scene.width=0.0141", "t_end=0.004", "output.every=10", "output.plot=false"]


class InterfaceLength(P.Probe):
    """The length of the psi = 0.5 contour (the trivial probe of issue 27's note)."""

    name = "interface_length"
    long_name = "length of the psi = 0.5 isocontour"

    def particles(self, f):
        return _length(P.Contour().particles(f))

    def band(self, f):
        return _length(P.Contour().band(f))


def _length(contour: np.ndarray) -> float:
    steps = np.diff(contour, axis=0)
    return float(np.nansum(np.hypot(steps[:, 0], steps[:, 1])))


@pytest.mark.parametrize("band", [False, True], ids=["particles", "band"])
def test_a_probe_is_one_class_and_one_line(band, tmp_path):
    config = composed(*SEED, *(["narrow_band=dendrite", "narrow_band.spacing=0.02"]
                               if band else []))
    stepper = build(config, dendrite.problem(config), band)
    centres = seed_centres(config, stepper.domain)
    chosen = [*dendrite.probes(config, centres, band), InterfaceLength()]  # the one line
    ds, _ = run_scene(config, stepper, chosen, dendrite.DEFAULT_T_END, names=dendrite.NAMES)
    length = ds["interface_length"]
    assert length.attrs["long_name"] == "length of the psi = 0.5 isocontour"
    assert length.dims == ("time",) and len(length) == len(ds.t)
    # at t = 0 the contour is the seed's circle, radius 0.1 (tanh profile: psi = 0.5 on it),
    # read on the band's lattice at 0.02 or from particles at 0.04 (2.5 spacings a radius)
    assert length.values[0] == pytest.approx(2 * math.pi * 0.1, rel=0.01 if band else 0.03)
    # and at the end the length of the last snapshot's contour, computed independently
    # on the band's lattice or on a grid of the particles' values
    if band:
        lattice = stepper.lattice
        grid_x, grid_y = P.lattice_axes(lattice)
        lines = isocontour(stepper.solver.psi.reshape(lattice.ny, lattice.nx), grid_x, grid_y)
        expected = sum(_length(line) for line in lines)
    else:
        expected = _length(P.Contour().particles(stepper.fields()))
    assert length.values[-1] == pytest.approx(expected, rel=1e-12)


def test_a_probe_a_method_does_not_measure_is_refused_before_the_loop(tmp_path):
    config = composed(*SEED, "solver=fd", "particles.spacing=0.02")
    stepper = build(config, dendrite.problem(config), False)
    assert stepper.kind == "grid" and not InterfaceLength().measures("grid")
    with pytest.raises(ConfigError, match=r"interface_length .* a grid stepper"):
        run_scene(config, stepper, [InterfaceLength()], dendrite.DEFAULT_T_END,
                  names=dendrite.NAMES)
    assert stepper.steps == 0


def test_record_schedule_keeps_the_last_step_and_spreads_the_snapshots():
    class Output:
        every, snapshots = 40, 3

    plan = record_schedule(100, Output())
    assert plan.record_steps == (0, 40, 80, 100)
    assert plan.snapshot_steps == {0, 80, 100}  # records 0, 1.5 -> 2 (to even), 3
    assert record_schedule(100, Output(), snapshots=False).snapshot_steps == frozenset()


PROTOCOL = ("kind", "steps", "dt", "step_errors", "advance", "state", "fields", "blow_up",
            "keep", "snapshot", "final_fields", "attrs")


@pytest.mark.parametrize("name", sorted(METHODS))
def test_every_method_has_the_stepper_protocol(name):
    method = METHODS[name]
    # the grid's dt is set when it is built; the others read their solver's
    missing = [key for key in PROTOCOL if key != "dt" and not hasattr(method, key)]
    assert not missing, missing
    # its kind (how probes read its fields) is its own name, or the name of the method it
    # extends and whose fields it shares (the 3D Gauss band: the Gauss band's)
    assert method.kind == name or (method.kind in METHODS and
                                   issubclass(method, METHODS[method.kind]))
