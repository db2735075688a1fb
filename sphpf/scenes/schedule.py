"""When a run steps, records and stops: its length (``steps`` or ``t_end``), the record and
snapshot steps, and the loop control the dendrite and PFHub band loops share (checkpoints,
stop requests)."""

from __future__ import annotations

import logging
import math

import numpy as np

from sphpf.io import Checkpoints
from sphpf.progress import StopRequests

log = logging.getLogger(__name__)


def record_schedule(steps: int, output) -> tuple[list[int], set[int]]:
    """The steps at which diagnostics are recorded (every ``output.every`` and the last) and
    the ``output.snapshots`` of them, evenly spread, at which the fields are kept."""
    record_steps = sorted(set(range(0, steps + 1, output.every)) | {steps})
    snapshot_steps = set(np.asarray(record_steps)[
        np.unique(np.linspace(0, len(record_steps) - 1, output.snapshots).round()
                  .astype(int))].tolist())
    return record_steps, snapshot_steps


def run_time(config, default_t_end: float) -> float | None:
    """The run's end time: ``t_end`` or the scene's default; None where ``steps`` sets it."""
    if config.steps is None:
        return config.t_end if config.t_end is not None else default_t_end
    return None


def step_count(config, dt: float, default_t_end: float) -> int:
    """The run's step count: ``steps``, or enough steps of ``dt`` to reach :func:`run_time`."""
    t_end = run_time(config, default_t_end)
    return int(config.steps) if t_end is None else max(1, int(math.ceil(t_end / dt - 1e-9)))


class RecordLoop:
    """The control both dendrite loops (full domain, narrow band) share: step to each
    record step not recorded yet, checkpoint every ``output.checkpoint_every`` steps, and
    stop on a whole step at a stop request (SIGINT, SIGTERM, SIGHUP:
    :class:`sphpf.progress.StopRequests`), checkpointing that state.

    ``step()`` advances ``stepper`` (its ``steps`` counts them) by one step; ``save_state()``
    writes the loop's whole state, records included; ``last_step()`` is the step of the
    last good state. ``for _ in loop.targets(...)`` yields at each record step reached;
    ``status`` says how the loop ended: ``completed``, ``interrupted ... by SIGTERM`` (the
    runner exits 128 + the signal), or what a caller that breaks for its own reason (a
    blow-up) set.
    """

    def __init__(self, stepper, step, checkpoints: Checkpoints | None, save_state, dt: float,
                 last_step):
        self.stepper, self.step, self.checkpoints = stepper, step, checkpoints
        self.save_state, self.dt, self.last_step = save_state, dt, last_step
        self.status = "completed"

    def _end(self, how: str) -> None:
        n = self.stepper.steps
        self.status = (f"interrupted at step {n} (t = {n * self.dt:.5g}){how}; the last good "
                       f"state (step {self.last_step()}) is saved")

    def targets(self, record_steps: list[int], recorded: list[int], stop: StopRequests,
                errors: tuple = ()):
        """The record steps after ``recorded[-1]``, each once the stepper reached it.
        ``errors``: exceptions a step may raise that leave the state whole (a band that
        cannot be rebuilt): they end the loop with the records kept, unsaved."""
        saved = self.stepper.steps  # a resumed state is on disk already
        for target in [s for s in record_steps if not recorded or s > recorded[-1]]:
            try:
                while self.stepper.steps < target and not stop.requested:
                    if self.checkpoints is not None and self.checkpoints.due(
                            self.stepper.steps) and self.stepper.steps != saved:
                        self.save_state()
                        saved = self.stepper.steps
                    self.step()
            except KeyboardInterrupt:  # a second Ctrl-C (or one raised in a step): the state
                # may be torn, so no checkpoint; the records are kept (the runner exits 130)
                self._end("")
                log.warning(self.status)
                return
            except errors as err:
                self.status = (f"stopped at step {self.stepper.steps}: {err}; the last good "
                               f"state (step {self.last_step()}) is saved")
                log.error(self.status)
                return
            if stop.requested:  # a whole step: checkpoint it, keep the records
                if self.checkpoints is not None:
                    self.save_state()
                self._end(f" by {stop.name}")
                if self.checkpoints is not None:
                    self.status += "; resume=true continues"
                log.warning(self.status)
                return
            yield target
