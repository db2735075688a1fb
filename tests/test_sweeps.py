"""Parallel sweeps on one machine: the joblib launcher (hydra/launcher=local) runs the jobs in
separate processes with Numba threads per job such that jobs x threads <= cores."""

import os

import xarray as xr
from test_run import cli


def test_parallel_sweep_uses_every_core_without_oversubscribing(tmp_path, monkeypatch):
    jobs = 3
    # a parent that asks for more threads than the cores must not oversubscribe the jobs
    monkeypatch.setenv("NUMBA_NUM_THREADS", str(2 * (os.cpu_count() or 1)))
    result = cli("-m", "hydra/launcher=local", "scene=peaks", "particles.n=9,11,13",
                 "kernel=mls_s4", f"hydra.sweep.dir={tmp_path / 'sweep'}", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    files = sorted((tmp_path / "sweep").glob("*/result.nc"))
    assert len(files) == jobs
    cores = os.cpu_count()
    parallel = min(jobs, cores)  # n_jobs = -1: one worker per core
    for path in files:
        with xr.open_dataset(path) as ds:
            threads = int(ds.attrs["numba_threads"])
        assert 1 <= threads and threads * parallel <= cores, (threads, parallel, cores)
