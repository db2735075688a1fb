"""Progress of a time loop: a tqdm bar on a terminal, periodic log lines otherwise (so
sweep logs stay readable); and the stop requests (catchable signals) it polls between steps."""

from __future__ import annotations

import logging
import math
import signal
import sys
import threading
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


class StopRequests:
    """SIGINT, SIGTERM and SIGHUP as a flag a time loop polls between steps, so it stops on
    a whole step, checkpoints that state and keeps its records.

    A signal raised as an exception could land between the swap of psi and that of T and
    leave a torn state; a flag cannot. A second SIGINT raises KeyboardInterrupt at once (a
    user who insists). Outside the main thread (where Python cannot install handlers) the
    loop runs without them. ``signum`` is the first signal received, or None.
    """

    SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                    if hasattr(signal, name))

    def __init__(self):
        self.signum: int | None = None
        self._previous: dict = {}

    def _handle(self, signum, frame) -> None:
        if self.signum == signal.SIGINT and signum == signal.SIGINT:
            raise KeyboardInterrupt
        self.signum = signum if self.signum is None else self.signum

    @property
    def requested(self) -> bool:
        return self.signum is not None

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name if self.signum is not None else ""

    def __enter__(self) -> StopRequests:
        if threading.current_thread() is threading.main_thread():
            for signum in self.SIGNALS:
                self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()
