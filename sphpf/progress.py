"""Progress of a time loop: a tqdm bar on a terminal, periodic log lines otherwise (so
sweep logs stay readable)."""

from __future__ import annotations

import logging
import math
import sys
import time

log = logging.getLogger(__name__)


class Progress:
    """A tqdm bar on a terminal; log lines (step, t, tip, solid fraction, rate, ETA) else."""

    def __init__(self, total: int):
        self.total, self.start = total, time.perf_counter()
        self.bar = None
        if sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="step", dynamic_ncols=True)

    def update(self, step: int, t: float, tip: float, fraction: float) -> None:
        elapsed = time.perf_counter() - self.start
        rate = step / elapsed if elapsed > 0 else 0.0
        if self.bar is not None:
            self.bar.n = step
            self.bar.set_postfix(t=f"{t:.4g}", tip=f"{tip:.4g}", solid=f"{fraction:.4f}")
            self.bar.refresh()
        else:
            eta = (self.total - step) / rate if rate > 0 else math.inf
            log.info("step %d/%d t=%.5g tip=%.4g solid=%.4f %.1f steps/s ETA %.0f s", step,
                     self.total, t, tip, fraction, rate, eta)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
