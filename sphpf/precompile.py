"""A fresh clone's Numba kernels compiled on a second core while the run compiles on the first.

A fresh clone's first default job spends most of its time compiling: Numba's cache (under
each module's ``__pycache__``) is empty. The run compiles its kernels in the order it needs
them, the build's first and the loop's last. :func:`start` launches
``python -m sphpf.precompile``, which compiles the default job's kernels (the manifest
``precompile.txt``: module, function and argument types, one kernel a line) in the opposite
order into the same cache. The two processes meet in the middle, and a kernel the run reaches
after the worker has cached it is loaded, not compiled. What is computed does not change: a
kernel loaded from the cache is the one the run would have compiled.

The worker starts only when the cache misses the manifest's last kernel (a warm cache starts
nothing) and the process may use more than one core; it runs at a low priority (nice 10), so
that a parallel loop keeps its cores, and ends with the run. ``SPHPF_PRECOMPILE=0`` turns it
off. A manifest gone stale (a kernel renamed, its arguments changed) only costs the speed-up:
an entry that no longer resolves is skipped. ``python benchmarks/precompile_manifest.py``
writes the manifest afresh from a default job run on an empty cache.
"""

from __future__ import annotations

import argparse
import importlib
import os
import subprocess
import sys
from pathlib import Path

MANIFEST = Path(__file__).with_name("precompile.txt")
ENV_SWITCH = "SPHPF_PRECOMPILE"


def read_manifest(path: Path = MANIFEST) -> list[tuple[str, str, str]]:
    """(module, function, argument types' repr) in the order the default job compiles them."""
    if not path.is_file():
        return []
    entries = []
    for line in path.read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            module, function, signature = line.split(" ", 2)
            entries.append((module, function, signature))
    return entries


def resolve(module: str, function: str, signature: str):
    """The dispatcher and the tuple of Numba types of one entry."""
    from numba.core import types

    dispatcher = getattr(importlib.import_module(module), function)
    # the reprs of Numba's types evaluate in its types namespace, but for bool (Python's)
    namespace = {**vars(types), "bool": types.boolean}
    return dispatcher, eval(signature, {"__builtins__": {}}, namespace)


def is_cached(dispatcher) -> bool:
    """Whether the dispatcher's cache index exists (some signature of it is cached)."""
    return Path(dispatcher._cache._cache_file._index_path).is_file()


def wanted() -> bool:
    """More than one core, not switched off, and the manifest's last kernel not cached."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else \
        (os.cpu_count() or 1)
    if os.environ.get(ENV_SWITCH, "1") == "0" or cores < 2:
        return False
    entries = read_manifest()
    if not entries:
        return False
    try:
        dispatcher, _ = resolve(*entries[-1])
        return not is_cached(dispatcher)
    except Exception:  # a stale manifest or a Numba without these internals: no worker
        return False


def start() -> subprocess.Popen | None:
    """The worker, when :func:`wanted`; None otherwise."""
    if not wanted():
        return None
    return subprocess.Popen([sys.executable, "-m", "sphpf.precompile"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def stop(worker: subprocess.Popen | None) -> None:
    """End the worker (a kernel it compiles half-way is not written: Numba writes a cache
    file under a temporary name and renames it)."""
    if worker is None or worker.poll() is not None:
        return
    worker.terminate()
    try:
        worker.wait(timeout=10)
    except subprocess.TimeoutExpired:
        worker.kill()
        worker.wait()


def compile_backwards(entries: list[tuple[str, str, str]]) -> int:
    """Compile each entry, the last first; skip a kernel some process has cached meanwhile,
    and an entry that does not resolve. The number compiled here."""
    compiled = 0
    for entry in reversed(entries):
        try:
            dispatcher, signature = resolve(*entry)
            if is_cached(dispatcher):  # the run got here first: the two have met
                continue
            dispatcher.compile(signature)
            compiled += 1
        except Exception:
            continue
    return compiled


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--manifest", type=Path, default=MANIFEST)
    args = parser.parse_args(argv)
    os.nice(10)
    compile_backwards(read_manifest(args.manifest))


if __name__ == "__main__":
    main()
