"""Parallel sweeps on one machine: the joblib launcher (hydra/launcher=local) runs the jobs in
separate processes with Numba threads per job such that jobs x threads <= cores."""

import os

import pytest
import xarray as xr
from test_run import cli


@pytest.mark.parametrize("n_jobs", [-1, 1])
def test_parallel_sweep_uses_every_core_without_oversubscribing(n_jobs, tmp_path, monkeypatch):
    """Each job runs cores // workers Numba threads (workers: the launcher's n_jobs, -1 for
    one per core): with one worker a job takes every core, with one per core each job one
    thread, whatever NUMBA_NUM_THREADS the parent set."""
    jobs = 3
    # a parent that asks for more threads than the cores must not oversubscribe the jobs
    monkeypatch.setenv("NUMBA_NUM_THREADS", str(2 * (os.cpu_count() or 1)))
    result = cli("-m", "hydra/launcher=local", f"hydra.launcher.n_jobs={n_jobs}",
                 "scene=peaks", "particles.n=9,11,13", "kernel=mls_s4",
                 f"hydra.sweep.dir={tmp_path / 'sweep'}", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    files = sorted((tmp_path / "sweep").glob("*/result.nc"))
    assert len(files) == jobs
    cores = os.cpu_count()
    workers = cores if n_jobs < 0 else min(n_jobs, cores)
    for path in files:
        with xr.open_dataset(path) as ds:
            threads = int(ds.attrs["numba_threads"])
        assert threads == max(1, cores // workers), (threads, workers, cores)
