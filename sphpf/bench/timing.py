"""The benchmark's one timing rule: the best of ``repeats`` windows of ``inner`` calls, after
one warm call (Numba compiled, caches filled), so a shared machine's noise only lengthens the
windows it lands in."""

from __future__ import annotations

import math
import time


def best_seconds(step, repeats: int, inner: int, warm: int = 1) -> float:
    """Seconds per ``step()`` call: the fastest of ``repeats`` windows of ``inner`` calls,
    after ``warm`` untimed calls."""
    for _ in range(warm):
        step()
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(inner):
            step()
        best = min(best, (time.perf_counter() - start) / inner)
    return best
