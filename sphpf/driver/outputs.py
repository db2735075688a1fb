"""The result dataset of a time loop: the probes' series over ``time``, the snapshots of the
fields on the result's nodes (and, for the band, its active nodes in a ragged layout), the
nodes, and the attributes every run records (how it ended, its steps and seconds, the
machine's peak memory)."""

from __future__ import annotations

import os
import platform
import resource

import numpy as np
import xarray as xr

from sphpf.driver.loop import Outcome

UNIT = {"units": "1"}


def run_attrs(outcome: Outcome) -> dict:
    """How the loop ended, its steps and seconds, the peak memory (PFHub's memory_usage,
    KB: ru_maxrss is in KiB on Linux) and the machine."""
    steps, wall = outcome.last_step, outcome.loop_seconds
    return {"status": outcome.status, "steps": int(steps), "loop_seconds": float(wall),
            "steps_per_second": float(steps / wall) if wall > 0 else 0.0,
            "seconds_per_step": float(wall / steps) if steps else 0.0,
            "peak_memory_kb": int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss),
            "cpu_architecture": platform.machine(), "cores": int(os.cpu_count() or 1)}


def dataset(outcome: Outcome, probes, x: np.ndarray, volume: np.ndarray, dt: float,
            names: dict[str, str], lattice_x: np.ndarray | None = None) -> xr.Dataset:
    """The probes' series, ``step`` and ``elapsed``; the snapshots (``psi``, ``T`` over
    ``(snapshot, node)``, long names from ``names``; the band's with ``lattice_x``); the
    nodes ``x``, ``y``, ``volume``; ``dt`` (with ``dt=adaptive``, the cap of its steps)."""
    records, snapshots = outcome.records, outcome.snapshots
    t = np.asarray(records["t"], dtype=float)
    series = {}
    for probe in probes:
        series.update(probe.variables(records[probe.name], t))
    data = {
        **series,
        "step": ("time", np.asarray(records["step"], dtype=np.int64),
                 {"long_name": "time step index"}),
        "elapsed": ("time", np.asarray(records["elapsed"], dtype=float),
                    {"long_name": "wall time of the time loop so far (records included)",
                     "units": "s"}),
        "psi": (("snapshot", "node"), np.array(snapshots["psi"]),
                {"long_name": names["psi"], **UNIT}),
        "T": (("snapshot", "node"), np.array(snapshots["T"]), {"long_name": names["T"], **UNIT}),
        "t_snapshot": ("snapshot", np.asarray(snapshots["t"], dtype=float),
                       {"long_name": "time of each snapshot", **UNIT}),
        "volume": ("node", volume, {"long_name": "particle or cell area", **UNIT}),
        "dt": ((), float(dt), {"long_name": "time step", **UNIT}),
    }
    if "band_ids" in snapshots:
        data.update(band_snapshots(snapshots, lattice_x))
    coords = {"t": ("time", t, {"long_name": "time", **UNIT}),
              "x": ("node", x[:, 0], {"long_name": "x", **UNIT}),
              "y": ("node", x[:, 1], {"long_name": "y", **UNIT})}
    return xr.Dataset(data, coords=coords)


def band_snapshots(snapshots: dict, lattice_x: np.ndarray) -> dict:
    """The band's active nodes and their psi at each snapshot, ragged: ``band_x``,
    ``band_y`` (and ``band_z`` in 3D), ``band_psi`` over ``band_node``, and per
    ``band_snapshot`` its ``band_start``, ``band_count``, ``band_t``."""
    counts = np.array([len(ids) for ids in snapshots["band_ids"]], dtype=np.int64)
    ids = np.concatenate(snapshots["band_ids"]) if len(counts) else np.zeros(0, np.int64)
    return {
        "band_start": ("band_snapshot", np.r_[0, np.cumsum(counts)[:-1]].astype(np.int64),
                       {"long_name": "first band_node of each band snapshot"}),
        "band_count": ("band_snapshot", counts, {"long_name": "band nodes of each snapshot"}),
        "band_t": ("band_snapshot", np.asarray(snapshots["t"], dtype=float),
                   {"long_name": "time of each band snapshot", **UNIT}),
        "band_x": ("band_node", lattice_x[ids, 0], {"long_name": "band node x", **UNIT}),
        "band_y": ("band_node", lattice_x[ids, 1], {"long_name": "band node y", **UNIT}),
        **({"band_z": ("band_node", lattice_x[ids, 2], {"long_name": "band node z", **UNIT})}
           if lattice_x.shape[1] == 3 else {}),
        "band_psi": ("band_node", np.concatenate(snapshots["band_psi"]) if len(counts) else
                     np.zeros(0), {"long_name": "psi at the band nodes", **UNIT}),
    }


def rebuild_log(log: dict[str, list]) -> dict:
    """The band's rebuilds over ``rebuild``: step, nodes whose Eq. 34 rows were built,
    active nodes after, seconds."""
    names = {"step": ("step of each band rebuild", np.int64, {}),
             "added": ("nodes whose Eq. 34 rows were built", np.int64, {}),
             "size": ("active nodes after the rebuild", np.int64, {}),
             "seconds": ("rebuild wall time", float, {"units": "s"})}
    return {f"rebuild_{key}": ("rebuild", np.asarray(log[key], dtype=dtype),
                               {"long_name": name, **extra})
            for key, (name, dtype, extra) in names.items()}


def contour_lines(lines: list[np.ndarray]) -> np.ndarray:
    """Isocontour lines as one vertex array, NaN rows between lines."""
    if not lines:
        return np.empty((0, 2))
    return np.vstack([np.vstack([line, [np.nan, np.nan]]) for line in lines])[:-1]


def walls(domain) -> dict:
    """The domain's boundary loops as ``wall_x``, ``wall_y`` (NaN between loops), so that
    figures and readers of the file alone can draw the walls and blank holes and cavities."""
    points = contour_lines(list(domain.boundary))
    return {"wall_x": ("wall_point", points[:, 0], {"long_name": "boundary loops, x (NaN "
                                                                "between loops)", **UNIT}),
            "wall_y": ("wall_point", points[:, 1], {"long_name": "boundary loops, y", **UNIT})}
