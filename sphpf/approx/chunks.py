"""The builders' centers in chunks on threads: a serial Numba kernel over a range of centers,
released from the GIL (``nogil=True``), called from a pool of Python threads.

Why not ``parallel=True``: Numba compiles a parallel kernel (its array analysis, the outlined
task, the callees linked in and optimized again) at 2-3x the cost of the serial one. The
RBF and MLS builds run once per discretization (the discretization cache keeps the rest),
so on a fresh clone their compilation outweighed what the threads save: the default job's
RBF build compiled in about 10 s parallel against 5 s serial (thread seconds, a loaded
machine) and runs in 1-2 s. Threads over the serial kernel keep the parallel speed at the
serial compile cost; each center is computed by the same code in either case, so the weights
do not depend on the threads.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numba


def over_chunks(rows, n: int, chunk: int, *args) -> None:
    """``rows(first, last, *args)`` over ``range(n)`` in ranges of ``chunk``, on as many
    threads as Numba's (``numba.get_num_threads()``: ``NUMBA_NUM_THREADS``, and a parallel
    sweep's share of the cores); one call when there is one chunk or one thread."""
    threads = min(numba.get_num_threads(), -(-n // chunk))
    if threads <= 1:
        rows(0, n, *args)
        return
    with ThreadPoolExecutor(threads) as pool:
        tasks = [pool.submit(rows, first, min(n, first + chunk), *args)
                 for first in range(0, n, chunk)]
        for task in tasks:
            task.result()  # re-raises a task's error
