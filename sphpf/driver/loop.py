"""The one time loop of every scene and method (as MOOSE's Executioner owns its problem's):
step a stepper to each record step, measure its probes there, keep the last good state and
the snapshots, checkpoint, stop on request, guard against blow-up, show progress, time it.

A stepper is any object with:

- ``kind``: ``"particles"``, ``"band"`` or ``"grid"``, how probes read its fields;
- ``steps`` (steps taken), ``t`` (the time reached), ``dt`` (one call of ``advance``; with
  ``dt=adaptive`` the cap of its steps, the step the schedule counts in), ``step_errors``
  (exceptions an ``advance`` may raise that leave the state whole: they end the loop with
  its records);
- ``advance(t_stop)``: one step, not past the time ``t_stop`` (and a band rebuild when one
  is due);
- ``state()``: the arrays a checkpoint holds, from which the stepper, built again with them
  (``resume=`` of its builder), continues bit for bit;
- ``fields()``: the view probes measure (:mod:`sphpf.driver.probes`);
- ``blow_up()``: what is out of range, or None;
- ``keep()``: copies of the state a result keeps (the last good state), and
  ``snapshot(kept)``: the part of it a snapshot stores.

The stepper records nothing; the loop records ``step``, ``t``, ``elapsed`` and each probe's
value at each record step. A checkpoint holds the stepper's state, the records, the
snapshots and the last good state, so a resumed run equals an uninterrupted one bit for bit
(wall-clock seconds aside). A stop request (SIGINT, SIGTERM, SIGHUP:
:class:`sphpf.progress.StopRequests`) ends the loop on a whole step, checkpointed; a second
Ctrl-C inside a step ends it without a checkpoint (the state may be torn); the records
are kept either way and the status says how the loop ended.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import numpy as np

from sphpf import ConfigError
from sphpf.driver.schedule import Schedule
from sphpf.io import Checkpoints, pack, unpack
from sphpf.progress import Progress, StopRequests

log = logging.getLogger(__name__)


@dataclass
class Outcome:
    """What the loop leaves: the records (one list per name), the snapshots, the last good
    state (``stepper.keep()`` at the last record, step ``last_step``), how the loop ended
    (``status``: ``completed``, ``interrupted ...``, ``blow-up ...``, ``stopped ...``) and
    its wall time (a resumed run's included)."""

    records: dict[str, list]
    snapshots: dict[str, list]
    last: dict[str, np.ndarray]
    last_step: int
    status: str
    loop_seconds: float


class _Run:
    """One loop's bookkeeping: the records, snapshots and last good state, what a
    checkpoint holds of them, and how it ended."""

    def __init__(self, stepper, probes, checkpoints: Checkpoints | None):
        self.stepper, self.probes, self.checkpoints = stepper, probes, checkpoints
        self.records = {"step": [], "t": [], "elapsed": [], **{p.name: [] for p in probes}}
        self.snapshots: dict[str, list] = {}
        self.last, self.last_step, self.last_t = stepper.keep(), stepper.steps, stepper.t
        self.status, self.before = "completed", 0.0
        resume = checkpoints.resume if checkpoints is not None else None
        if resume is not None:
            arrays, attrs = resume
            self.records.update(unpack("record", arrays))
            self.snapshots.update(unpack("snapshot", arrays))
            self.last = {key[5:]: arrays[key] for key in arrays if key.startswith("last.")}
            self.last_step, self.last_t = int(arrays["last_step"]), float(arrays["last_t"])
            self.before = float(attrs.get("loop_seconds", 0.0))
        self.start = time.perf_counter() - self.before
        self.saved = stepper.steps  # the step checkpointed last (a resumed one is on disk)

    def save(self) -> None:
        self.checkpoints.save(self.stepper.steps, {
            **self.stepper.state(), **pack("record", self.records),
            **pack("snapshot", self.snapshots), "last_step": np.array(self.last_step),
            "last_t": np.array(self.last_t),
            **{f"last.{key}": np.asarray(value) for key, value in self.last.items()}},
            loop_seconds=time.perf_counter() - self.start)

    def end(self, how: str) -> None:
        n = self.stepper.steps
        self.status = (f"interrupted at step {n} (t = {self.stepper.t:.5g}){how}; the "
                       f"last good state (step {self.last_step}) is saved")

    def record_times(self, schedule: Schedule) -> list[float]:
        """The times of the record steps still ahead: a fixed step reaches ``target dt`` at
        step ``target`` exactly (``steps dt < target dt`` is ``steps < target``), an
        adaptive one lands on it; the last is ``t_end`` for an adaptive clock."""
        dt, done = self.stepper.dt, self.records["t"][-1] if self.records["t"] else None
        return [min(target * dt, schedule.t_end) for target in schedule.record_steps
                if done is None or target * dt > done]

    def step_to(self, t_stop: float, stop: StopRequests) -> None:
        """Step to ``t_stop`` or a stop request, checkpointing when one is due."""
        stepper, checkpoints = self.stepper, self.checkpoints
        while stepper.t < t_stop and not stop.requested:
            if checkpoints is not None and checkpoints.due(stepper.steps) and \
                    stepper.steps != self.saved:
                self.save()
                self.saved = stepper.steps
            stepper.advance(t_stop)

    def record(self, snapshot: bool) -> None:
        stepper = self.stepper
        fields = stepper.fields()
        values = {"step": stepper.steps, "t": stepper.t,
                  **{probe.name: probe(fields) for probe in self.probes},
                  "elapsed": time.perf_counter() - self.start}
        for key, value in values.items():
            self.records[key].append(value)
        self.last, self.last_step, self.last_t = stepper.keep(), stepper.steps, stepper.t
        if snapshot:
            self.add_snapshot()

    def add_snapshot(self) -> None:
        for key, value in {"step": self.last_step, "t": self.last_t,
                           **self.stepper.snapshot(self.last)}.items():
            self.snapshots.setdefault(key, []).append(value)


def headline_value(value) -> float:
    """A record's value as one number for the progress line: an array's largest finite."""
    values = np.atleast_1d(np.asarray(value, dtype=float))
    return float(np.nanmax(values)) if np.isfinite(values).any() else math.nan


def run(stepper, probes, schedule: Schedule, checkpoints: Checkpoints | None = None,
        headline: tuple[str | None, str | None] = (None, None)) -> Outcome:
    """Step ``stepper`` through ``schedule`` measuring ``probes`` (module docstring);
    ``checkpoints`` saves the loop every ``output.checkpoint_every`` steps and on a stop
    request, and holds the state to resume from (the stepper was built from it).
    ``headline``: the records shown as the progress line's tip and solid fraction."""
    missing = [probe.name for probe in probes if not probe.measures(stepper.kind)]
    if missing:
        raise ConfigError(f"the probes {', '.join(missing)} do not measure a {stepper.kind} "
                          "stepper: choose another solver or narrow_band for this scene")
    loop = _Run(stepper, probes, checkpoints)
    if loop.before or stepper.steps:
        log.info("resumed at step %d of %d", stepper.steps, schedule.steps)
    progress = Progress(schedule.steps)
    with StopRequests() as stop:
        for t_stop in loop.record_times(schedule):
            try:
                loop.step_to(t_stop, stop)
            except KeyboardInterrupt:  # a second Ctrl-C (or one raised in a step): the
                # state may be torn, so no checkpoint; the records are kept (exit 130)
                loop.end("")
                log.warning(loop.status)
                break
            except stepper.step_errors as err:
                loop.status = (f"stopped at step {stepper.steps}: {err}; the last good state "
                               f"(step {loop.last_step}) is saved")
                log.error(loop.status)
                break
            if stop.requested:  # a whole step: checkpoint it, keep the records
                if checkpoints is not None:
                    loop.save()
                loop.end(f" by {stop.name}" + ("; resume=true continues"
                                               if checkpoints is not None else ""))
                log.warning(loop.status)
                break
            bad = stepper.blow_up()
            if bad is not None:
                n = stepper.steps
                loop.status = (f"blow-up at step {n} (t = {stepper.t:.5g}): {bad}; the "
                               f"last good state (step {loop.last_step}) is saved")
                log.error(loop.status)
                break
            loop.record(stepper.steps in schedule.snapshot_steps)
            tip, fraction = (loop.records[key][-1] if key else math.nan for key in headline)
            # with dt=adaptive the bar counts in steps of its cap (the schedule's)
            progress.update(round(stepper.t / stepper.dt), stepper.t, headline_value(tip),
                            headline_value(fraction))
    progress.close()
    seconds = time.perf_counter() - loop.start
    steps = loop.snapshots.get("step", [])
    if not steps or steps[-1] != loop.last_step:  # the last good state is always kept
        loop.add_snapshot()
    return Outcome(loop.records, loop.snapshots, loop.last, loop.last_step, loop.status,
                   seconds)
