"""A scene's time loop, composed: the schedule from the stepper's step, the loop
(:mod:`sphpf.driver.loop`), the result dataset with the probes' series, the snapshots, the
band's rebuild log, and the stepper's and the loop's attributes."""

from __future__ import annotations

import math

import xarray as xr

from sphpf import NumericalError
from sphpf.driver import outputs
from sphpf.driver.loop import Outcome, run
from sphpf.driver.schedule import record_schedule, run_time, step_count


def run_scene(config, stepper, probes, t_end: float, checkpoints=None, *,
              names: dict[str, str], headline=(None, None), snapshots: bool = True,
              output=None) -> tuple[xr.Dataset, Outcome]:
    """Run ``stepper`` to ``t_end`` (or ``steps``) measuring ``probes``; the result and the
    loop's outcome (its last good state for the scene's final outputs). ``names``: the
    long names of the snapshots' ``psi`` and ``T``; ``snapshots=False`` keeps the final
    state only; ``output`` replaces ``config.output`` (a record cadence of the scene's)."""
    steps = step_count(config, stepper.dt, t_end)  # an adaptive clock's: of its cap
    end = run_time(config, t_end) if stepper.clock.adaptive else math.inf
    plan = record_schedule(steps, output or config.output, snapshots, end)
    outcome = run(stepper, probes, plan, checkpoints, headline)
    if not outcome.records["step"]:  # nothing to write: the loop failed before its first
        raise NumericalError(outcome.status)
    ds = outputs.dataset(outcome, probes, stepper.x, stepper.volume, stepper.dt, names,
                         getattr(stepper, "lattice_x", None))
    if getattr(stepper, "rebuild_log", None) is not None:  # a band's rebuilds
        ds = ds.assign(outputs.rebuild_log(stepper.rebuild_log))
    ds.attrs.update({**stepper.attrs(), **outputs.run_attrs(outcome)})
    return ds, outcome
