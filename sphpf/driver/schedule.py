"""When a run steps, records and stops: its length (``steps`` or ``t_end``) and the record
and snapshot steps (``output.every``, ``output.snapshots``)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Schedule:
    """A run's steps: ``steps`` in all, diagnostics at ``record_steps`` (0, every
    ``output.every``, the last), the fields kept at ``snapshot_steps`` (a subset of them; the
    last good state is always kept). ``t_end``: where an adaptive clock's last record lands
    (a fixed step ends at ``steps dt``, the first step at or past the end time)."""

    steps: int
    record_steps: tuple[int, ...]
    snapshot_steps: frozenset[int]
    t_end: float = math.inf


def record_schedule(steps: int, output, snapshots: bool = True,
                    t_end: float = math.inf) -> Schedule:
    """Records every ``output.every`` steps and at the last; ``output.snapshots`` of them,
    evenly spread, keep the fields (none with ``snapshots=False``: the final state only)."""
    record_steps = sorted(set(range(0, steps + 1, output.every)) | {steps})
    snapshot_steps = set(np.asarray(record_steps)[
        np.unique(np.linspace(0, len(record_steps) - 1, output.snapshots).round()
                  .astype(int))].tolist()) if snapshots else set()
    return Schedule(steps, tuple(record_steps), frozenset(snapshot_steps), t_end)


def run_time(config, default_t_end: float) -> float | None:
    """The run's end time: ``t_end`` or the scene's default; None where ``steps`` sets it."""
    if config.steps is None:
        return config.t_end if config.t_end is not None else default_t_end
    return None


def step_count(config, dt: float, default_t_end: float) -> int:
    """The run's step count: ``steps``, or enough steps of ``dt`` to reach :func:`run_time`."""
    t_end = run_time(config, default_t_end)
    return int(config.steps) if t_end is None else max(1, int(math.ceil(t_end / dt - 1e-9)))
