"""``python -m sphpf.export RUN_DIR``: a run's result file in the formats other tools read.

- ``snapshot_<k>.vtu`` (one per snapshot) and ``snapshots.pvd`` (the time series ParaView
  opens as one): the snapshot fields (psi, T, ...) as point data on the domain nodes, with a
  triangulation of the nodes that does not bridge holes or cavities (the walls recorded in
  the result file), through meshio.
- ``timeseries.csv``: every per-record series (time, solid fraction, tip distance, ...), and
  PFHub's upload layout, one two-column file per quantity: ``solid_fraction.csv``,
  ``tip_position.csv`` and, where the run records one, ``free_energy.csv``.

Every file is written to a temporary name in the same directory and renamed, so a reader
never sees half a file. Reads the result file only; imports no solver.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np
import pandas as pd
import xarray as xr

from sphpf.geometry.curves import triangles_inside
from sphpf.io import atomic_path, load, wall_loops
from sphpf.particles import DOMAIN

RESULT_NAME = "result.nc"
# PFHub's names for sphpf's series (time is PFHub's x column in each file)
PFHUB_SERIES = {"solid_fraction": "solid_fraction", "tip_distance": "tip_position",
                "free_energy": "free_energy"}


def _replace_into(path: Path, write) -> Path:
    """``write(tmp)`` on a temporary name, renamed to ``path`` when done
    (:func:`sphpf.io.atomic_path`)."""
    with atomic_path(path) as tmp:
        write(tmp)
    return path


def domain_nodes(ds: xr.Dataset) -> np.ndarray:
    """Indices of the nodes that are domain particles (ghosts, where recorded, left out)."""
    if "kind" in ds:
        return np.flatnonzero(ds.kind.values == DOMAIN)
    return np.arange(ds.sizes["node"])


def snapshot_fields(ds: xr.Dataset) -> list[str]:
    return [name for name, var in ds.data_vars.items() if var.dims == ("snapshot", "node")]


def write_vtu(ds: xr.Dataset, out_dir: Path) -> list[Path]:
    """One VTU file per snapshot and the PVD collection that orders them in time."""
    import meshio

    nodes = domain_nodes(ds)
    points = np.column_stack([ds.x.values[nodes], ds.y.values[nodes]])
    triangles = triangles_inside(points, wall_loops(ds))
    points3 = np.column_stack([points, np.zeros(len(points))])  # VTK points are 3D
    fields = snapshot_fields(ds)
    times = ds.t_snapshot.values if "t_snapshot" in ds else np.arange(ds.sizes["snapshot"])
    written = []
    for k in range(ds.sizes["snapshot"]):
        mesh = meshio.Mesh(points3, [("triangle", triangles)],
                           point_data={name: ds[name].values[k, nodes] for name in fields})
        path = out_dir / f"snapshot_{k:03d}.vtu"
        written.append(_replace_into(
            path, lambda tmp, mesh=mesh: meshio.write(tmp, mesh, file_format="vtu")))
    entries = "\n".join(f'    <DataSet timestep={quoteattr(repr(float(t)))} file='
                        f'{quoteattr(p.name)}/>' for t, p in zip(times, written, strict=True))
    collection = ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n'
                  f"  <Collection>\n{entries}\n  </Collection>\n</VTKFile>\n")
    written.append(_replace_into(out_dir / "snapshots.pvd",
                                 lambda tmp: Path(tmp).write_text(collection)))
    return written


def time_series(ds: xr.Dataset) -> pd.DataFrame:
    """Every one-dimensional series over ``time``, with the time as the first column."""
    columns = {"time": ds.t.values} if "t" in ds.coords else {}
    for name, var in ds.data_vars.items():
        if var.dims == ("time",):
            columns[name] = var.values
    return pd.DataFrame(columns)


def write_csv(ds: xr.Dataset, out_dir: Path) -> list[Path]:
    table = time_series(ds)
    written = [_replace_into(out_dir / "timeseries.csv",
                             lambda tmp: table.to_csv(tmp, index=False))]
    if "time" not in table:
        return written
    for ours, theirs in PFHUB_SERIES.items():
        if ours in table:
            pair = table[["time", ours]].rename(columns={ours: theirs})
            written.append(_replace_into(out_dir / f"{theirs}.csv",
                                         lambda tmp, pair=pair: pair.to_csv(tmp, index=False)))
    return written


def export(run_dir: str | os.PathLike, out_dir: str | os.PathLike | None = None) -> list[Path]:
    """Write the VTU/PVD snapshots and the CSV series of ``run_dir``'s result file into
    ``out_dir`` (default ``run_dir/export``); return the files written."""
    run_dir = Path(run_dir)
    result = run_dir / RESULT_NAME
    if not result.is_file():
        raise FileNotFoundError(f"{result}: no result file (is {run_dir} a run directory?)")
    out = Path(out_dir) if out_dir is not None else run_dir / "export"
    out.mkdir(parents=True, exist_ok=True)
    ds = load(result)
    written = write_vtu(ds, out) if "snapshot" in ds.dims and snapshot_fields(ds) else []
    return written + write_csv(ds, out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sphpf.export", description=__doc__.split(
        "\n\n")[0].split(": ", 1)[1])
    parser.add_argument("run_dir", help="a run directory (holding result.nc)")
    parser.add_argument("--out", default=None, help="where to write (default RUN_DIR/export)")
    args = parser.parse_args(argv)
    try:
        written = export(args.run_dir, args.out)
    except (FileNotFoundError, OSError, ValueError) as err:
        print(f"sphpf.export: error: {err}", file=sys.stderr)
        return 2
    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
