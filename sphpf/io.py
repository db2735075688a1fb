"""Result files: one self-describing NetCDF file per run, written atomically."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import xarray as xr


def _netcdf_safe(attrs: dict) -> dict:
    """NetCDF attributes must be str, numbers or arrays: bools become ints, None ''."""
    safe = {}
    for key, value in attrs.items():
        if isinstance(value, bool) or isinstance(value, np.bool_):
            safe[key] = int(value)
        elif value is None:
            safe[key] = ""
        elif isinstance(value, (list, tuple)):
            safe[key] = ", ".join(map(str, value))
        else:
            safe[key] = value
    return safe


def save(dataset: xr.Dataset, path: str | os.PathLike) -> Path:
    """Write ``dataset`` to ``path`` (NetCDF4) through a temporary name, so a crash never
    leaves a half-written result under the final name."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    dataset = dataset.copy()
    dataset.attrs = _netcdf_safe(dataset.attrs)
    for name in dataset.variables:
        dataset[name].attrs = _netcdf_safe(dataset[name].attrs)
    tmp = path.with_name(path.name + ".tmp")
    dataset.to_netcdf(tmp, engine="netcdf4")
    os.replace(tmp, path)
    return path


def load(path: str | os.PathLike) -> xr.Dataset:
    """Read a result file fully into memory (the file is closed on return)."""
    with xr.open_dataset(path, engine="netcdf4") as ds:
        return ds.load()


def wall_loops(ds: xr.Dataset) -> list[np.ndarray]:
    """The closed boundary loops a result file records in ``wall_x``, ``wall_y`` (NaN between
    loops); empty when it records none."""
    if "wall_x" not in ds:
        return []
    points = np.column_stack([ds.wall_x.values, ds.wall_y.values])
    pieces = np.split(points, np.flatnonzero(np.isnan(points[:, 0])))
    loops = [piece[~np.isnan(piece[:, 0])] for piece in pieces]
    return [loop for loop in loops if len(loop) >= 3]
