"""Every scene and method's reduced run against its result stored before the time loops
became one driver over steppers and probes (issue 27): every variable and every attribute
the stored result has that is not a wall-clock second, the number of a machine or the
config's text, present and equal with ``numpy.array_equal`` (NaN equal to NaN). A run may
record more than it did (the driver gives every method the same records: the walls, the
band's snapshots, ``elapsed``); nothing it recorded may change.

The stored results are in ``tests/data/loop_golden/<case>.nc``. They were written by this
test on main before the change (``SPHPF_WRITE_GOLDEN=1 python -m pytest
tests/test_loop_golden.py``) on this kind of machine, with the suite's own settings
(2 xdist workers, Numba's default threads). A change that moves any number on purpose
rewrites them and says so in its note.
"""

import os
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from conftest import composed

from sphpf.io import load
from sphpf.runner import run

GOLDEN = Path(__file__).parent / "data" / "loop_golden"
WRITE = os.environ.get("SPHPF_WRITE_GOLDEN") == "1"

SMALL = ["geometry.length=1.2", "particles.spacing=0.04", "kernel=mls_s4", "t_end=0.02",
         "output.every=20", "output.plot=false"]
PFHUB = ["scene=pfhub_bm3", "kernel=mls_s4", "geometry.length=24", "t_end=10",
         "output.every=25", "output.plot=false"]
# (overrides, base): base () is the shipped defaults (the disk, mesh particles, the band)
CASES = {
    "default_job": (["t_end=0.03", "output.every=40", "output.snapshots=2",
                     "output.plot=false"], ()),
    "seed_off": (["scene=seed", *SMALL], None),
    "seed_fd": (["scene=seed", "solver=fd", *SMALL], None),
    "seed_band": (["scene=seed", "narrow_band=dendrite", "narrow_band.spacing=0.02", *SMALL],
                  None),
    "multi_seed_off": (["scene=multi_seed", "scene.count=2", "scene.min_gap=0.3",
                        "scene.radius=0.06", *SMALL], None),
    "multi_seed_band": (["scene=multi_seed", "scene.count=2", "scene.min_gap=0.3",
                         "scene.radius=0.06", "narrow_band=dendrite",
                         "narrow_band.spacing=0.02", *SMALL], None),
    "planar_off": (["scene=planar", "scene.height=0.2", *SMALL], None),
    "planar_band": (["scene=planar", "scene.height=0.2", "narrow_band=dendrite",
                     "narrow_band.spacing=0.02", *SMALL], None),
    "heat": (["scene=heat", "particles.spacing=0.1", "kernel=mls_s4", "output.plot=false"],
             None),
    "pfhub_particles": ([*PFHUB, "particles.spacing=0.8"], None),
    "pfhub_band": ([*PFHUB, "particles.spacing=1.6", "narrow_band=on",
                    "narrow_band.spacing=0.8"], None),
    "pfhub_fd": ([*PFHUB, "solver=fd", "particles.spacing=0.8"], None),
    "kr_steady_tip": (["scene=kr_steady_tip", "narrow_band.spacing=0.8", "geometry.length=60",
                       "steps=300", "scene.velocity_window=20", "scene.record_interval=5",
                       "output.plot=false", "cache.enabled=false"], ()),
}

# attributes that measure the machine or the clock, or repeat the config's text; and the
# checkpoints written (PFHub's whole-square loops checkpoint now, as every loop of the driver)
VARYING = ("seconds", "per_second", "per_step", "peak_memory", "version", "threads",
           "cpu", "cores", "platform", "config", "title", "checkpoints_written")
WALL_CLOCK_VARIABLES = ("elapsed", "rebuild_seconds")


def comparable(ds: xr.Dataset) -> xr.Dataset:
    ds = ds.drop_vars([name for name in WALL_CLOCK_VARIABLES if name in ds])
    ds.attrs = {key: value for key, value in ds.attrs.items()
                if not any(word in key for word in VARYING)}
    return ds


@pytest.mark.parametrize("case", sorted(CASES))
def test_reduced_run_equals_its_result_before_the_one_loop_driver(case, tmp_path):
    overrides, base = CASES[case]
    config = composed(*overrides) if base is None else composed(*overrides, base=base)
    ds = comparable(load(run(config, tmp_path)))
    path = GOLDEN / f"{case}.nc"
    if WRITE:
        GOLDEN.mkdir(parents=True, exist_ok=True)
        ds.to_netcdf(path, encoding={name: {"zlib": True, "complevel": 4}
                                     for name in ds.data_vars})
    stored = comparable(load(path))
    assert set(stored.data_vars) <= set(ds.data_vars)
    assert set(stored.coords) <= set(ds.coords)
    for name in [*stored.data_vars, *stored.coords]:
        now, before = ds[name].values, stored[name].values
        assert now.shape == before.shape, name
        assert np.array_equal(now, before, equal_nan=now.dtype.kind == "f"), name
    assert stored.attrs.keys() <= ds.attrs.keys()
    for key, value in stored.attrs.items():
        assert np.array_equal(np.asarray(ds.attrs[key]), np.asarray(value),
                              equal_nan=np.asarray(value).dtype.kind == "f"), key
