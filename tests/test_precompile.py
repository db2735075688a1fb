"""The background compiler of a fresh clone's first run (sphpf.precompile): its manifest
names kernels that exist with argument types Numba reads back, what its worker compiles a
second process loads from the cache without compiling, and (slow) the manifest is what the
default job compiles on an empty cache."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
from numba.core import types
from numba.core.dispatcher import Dispatcher

from sphpf import precompile

ROOT = Path(__file__).parents[1]


def test_every_manifest_entry_resolves_to_a_cached_kernel_and_its_types():
    entries = precompile.read_manifest()
    assert len(entries) >= 10
    assert len(set(entries)) == len(entries)
    for entry in entries:
        dispatcher, signature = precompile.resolve(*entry)
        assert isinstance(dispatcher, Dispatcher), entry
        assert dispatcher._cache.__class__.__name__ == "FunctionCache", entry  # cache=True
        assert isinstance(signature, tuple) and signature, entry
        assert all(isinstance(t, types.Type) for t in signature), entry
        assert repr(signature) == entry[2]  # the repr reads back to the same types


# a small kernel of the manifest, and a call of it with arguments of its recorded types
CHILD = """
import numpy as np
from numba.core import event
from sphpf.solvers import band_kernels
compiles = []
class Count(event.Listener):
    def on_start(self, ev): compiles.append(ev.data["dispatcher"].py_func.__name__)
    def on_end(self, ev): pass
field = np.zeros(4)
with event.install_listener("numba:compile", Count()):
    band_kernels.scatter(np.array([2.0, 5.0]), np.array([1, 3]), field)
print(compiles, field.tolist())
"""


def test_what_the_worker_compiled_a_second_process_loads_without_compiling(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba"), "PYTHONPATH": str(ROOT)}
    entry = next(e for e in precompile.read_manifest() if e[1] == "scatter")

    def child() -> str:
        return subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True,
                              text=True, check=True).stdout.strip()

    # an empty cache: the call compiles scatter itself
    assert child() == "['scatter'] [0.0, 2.0, 0.0, 5.0]"
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba_worker")
    compiled = subprocess.run(
        [sys.executable, "-c", "import sys; from sphpf import precompile; "
         f"print(precompile.compile_backwards([{entry!r}]))"],
        env=env, capture_output=True, text=True, check=True).stdout.strip()
    assert compiled == "1"
    assert child() == "[] [0.0, 2.0, 0.0, 5.0]"  # loaded from the worker's cache


def test_no_worker_when_switched_off_or_warm(monkeypatch):
    monkeypatch.setenv(precompile.ENV_SWITCH, "0")
    assert precompile.start() is None
    monkeypatch.setenv(precompile.ENV_SWITCH, "1")
    dispatcher, signature = precompile.resolve(*precompile.read_manifest()[-1])
    dispatcher.compile(signature)  # cached now (this checkout's cache), so: warm
    assert precompile.is_cached(dispatcher) and not precompile.wanted()


@pytest.mark.slow
def test_the_manifest_is_what_the_default_job_compiles(tmp_path):
    """Recorded afresh (a default job on an empty cache) the manifest is the committed one:
    otherwise run ``python benchmarks/precompile_manifest.py``."""
    out = tmp_path / "precompile.txt"
    subprocess.run([sys.executable, str(ROOT / "benchmarks" / "precompile_manifest.py"),
                    "--out", str(out)], check=True, capture_output=True)
    assert precompile.read_manifest(out) == precompile.read_manifest()
