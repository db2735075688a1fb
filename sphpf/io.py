"""Files: one self-describing NetCDF result per run, checkpoints of a time loop's state, and
the one way every file is written (:func:`atomic_path`: a temporary name in the same
directory, renamed over the final name, so a reader or a killed run never leaves half a
file under a name that looks finished)."""

from __future__ import annotations

import contextlib
import json
import os
import time
import zipfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import xarray as xr

CHECKPOINT_GLOB = "checkpoint-*.npz"


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it over ``path`` when the block ends
    without error, remove it otherwise.

    The temporary name starts with a dot and carries the process id, so a directory scan for
    results never matches it and two writers never share it. ``os.replace`` is atomic on
    POSIX within one file system, which the same directory guarantees. (No fsync: a SIGKILL
    keeps the page cache; only a power cut could lose the renamed data.)
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def save_figure(figure, path: str | os.PathLike, **kwargs) -> Path:
    """``figure.savefig`` to ``path`` atomically (the format from the final name's suffix)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        figure.savefig(tmp, format=kwargs.pop("format", path.suffix.lstrip(".") or "png"),
                       **kwargs)
    return path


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
    """Write ``dataset`` to ``path`` (NetCDF4) atomically."""
    path = Path(path)
    dataset = dataset.copy()
    dataset.attrs = _netcdf_safe(dataset.attrs)
    for name in dataset.variables:
        dataset[name].attrs = _netcdf_safe(dataset[name].attrs)
    with atomic_path(path) as tmp:
        dataset.to_netcdf(tmp, engine="netcdf4")
    return path


def load(path: str | os.PathLike) -> xr.Dataset:
    """Read a result file fully into memory (the file is closed on return)."""
    with xr.open_dataset(path, engine="netcdf4") as ds:
        return ds.load()


def read_attrs(path: str | os.PathLike) -> dict | None:
    """A result file's global attributes, or None when it is missing or unreadable (a
    file cut short by a crash before the rename cannot exist, but a foreign one can)."""
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            return dict(ds.attrs)
    except (OSError, ValueError, RuntimeError):
        return None


# --------------------------------------------------------------------------- checkpoints


def checkpoint_path(directory: str | os.PathLike, step: int) -> Path:
    return Path(directory) / f"checkpoint-{step:010d}.npz"


def save_checkpoint(path: str | os.PathLike, arrays: dict[str, np.ndarray],
                    attrs: dict) -> Path:
    """Write ``arrays`` and the JSON-able ``attrs`` to one ``.npz`` file atomically
    (uncompressed: compression would cost more than the write it saves)."""
    with atomic_path(path) as tmp, open(tmp, "wb") as handle:
        np.savez(handle, __attrs__=np.array(json.dumps(attrs)), **arrays)
    return Path(path)


def checkpoint_attrs(path: str | os.PathLike) -> dict | None:
    """A checkpoint's attributes alone (the arrays are not read); None if unreadable."""
    try:
        with np.load(path, allow_pickle=False) as data:
            return json.loads(str(data["__attrs__"]))
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        return None


def load_checkpoint(path: str | os.PathLike) -> tuple[dict[str, np.ndarray], dict]:
    """The arrays and attributes of a checkpoint written by :func:`save_checkpoint`."""
    with np.load(path, allow_pickle=False) as data:
        arrays = {name: data[name] for name in data.files if name != "__attrs__"}
        return arrays, json.loads(str(data["__attrs__"]))


def checkpoints(directory: str | os.PathLike) -> list[Path]:
    """The checkpoints in ``directory``, oldest step first."""
    return sorted(Path(directory).glob(CHECKPOINT_GLOB))


def pack(prefix: str, columns: dict[str, list]) -> dict[str, np.ndarray]:
    """Record columns (lists of numbers or of arrays) as checkpoint arrays named
    ``<prefix>.<column>``; a column of arrays of different lengths (a band snapshot's
    nodes) is stored concatenated, with the lengths in ``<prefix>-sizes.<column>``."""
    arrays = {}
    for key, values in columns.items():
        if len({np.shape(v) for v in values}) > 1:
            arrays[f"{prefix}.{key}"] = np.concatenate(values)
            arrays[f"{prefix}-sizes.{key}"] = np.array([len(v) for v in values], np.int64)
        else:
            arrays[f"{prefix}.{key}"] = np.asarray(values)
    return arrays


def unpack(prefix: str, arrays: dict[str, np.ndarray]) -> dict[str, list]:
    """The inverse of :func:`pack`: each column as a list (of scalars or of rows)."""
    columns = {}
    for name, values in arrays.items():
        if not name.startswith(prefix + "."):
            continue
        key = name[len(prefix) + 1:]
        sizes = arrays.get(f"{prefix}-sizes.{key}")
        if sizes is not None:
            values = np.split(values, np.cumsum(sizes)[:-1])
        columns[key] = [v.item() if v.ndim == 0 else v for v in values]
    return columns


class Checkpoints:
    """A time loop's checkpoints in one run directory: written every ``every`` steps
    (:meth:`due`), the last ``keep`` kept, and the state to resume from (``resume``: the
    arrays and attributes of the checkpoint the run continues from, or None).

    ``attrs`` (the run's config hash and config text) go into every file, so a later run can
    tell whose state it is before reading the arrays.
    """

    def __init__(self, directory: str | os.PathLike, every: int | None, attrs: dict,
                 resume: tuple[dict, dict] | None = None, keep: int = 2):
        self.directory, self.every, self.attrs, self.keep = Path(directory), every, attrs, keep
        self.resume = resume
        self.seconds = 0.0  # time spent writing, for the overhead the result records
        self.written = 0

    def due(self, step: int) -> bool:
        return bool(self.every) and step > 0 and step % self.every == 0

    def save(self, step: int, arrays: dict[str, np.ndarray], **extra) -> Path:
        start = time.perf_counter()
        path = save_checkpoint(checkpoint_path(self.directory, step), arrays,
                               {**self.attrs, **extra, "step": int(step)})
        for old in checkpoints(self.directory)[:-self.keep]:
            old.unlink(missing_ok=True)
        self.seconds += time.perf_counter() - start
        self.written += 1
        return path

    def clear(self) -> None:
        """Remove this run's checkpoints (its result file now holds everything)."""
        for path in checkpoints(self.directory):
            path.unlink(missing_ok=True)

def wall_loops(ds: xr.Dataset) -> list[np.ndarray]:
    """The closed boundary loops a result file records in ``wall_x``, ``wall_y`` (NaN between
    loops); empty when it records none."""
    if "wall_x" not in ds:
        return []
    points = np.column_stack([ds.wall_x.values, ds.wall_y.values])
    pieces = np.split(points, np.flatnonzero(np.isnan(points[:, 0])))
    loops = [piece[~np.isnan(piece[:, 0])] for piece in pieces]
    return [loop for loop in loops if len(loop) >= 3]
