"""``python -m sphpf.export RUN_DIR``: a run's result file in the formats other tools read.

- ``snapshot_<k>.vtu`` (one per snapshot) and ``snapshots.pvd`` (the time series ParaView
  opens as one): the snapshot fields (psi, T, ...) as point data on the domain nodes, with a
  triangulation of the nodes that does not bridge holes or cavities (the walls recorded in
  the result file), through meshio. In 3D (a result with ``z``): the nodes with their
  tetrahedra where the particles are a mesh (the result's ``tetrahedra``), else one vertex
  cell per node (a point cloud; ParaView's Delaunay 3D filter meshes it if wanted).
- ``phi_fine.vti`` (a 3D band's result): the band's last phi on its key grid (``phi_fine``,
  cropped to the crystal) as VTK image data, the field ParaView contours at the band's
  resolution (the snapshots hold the heat particles' coarser copy).
- ``timeseries.csv``: every per-record series (time, solid fraction, tip distance, ...), and
  PFHub's upload layout, one two-column file per quantity: ``solid_fraction.csv``,
  ``tip_position.csv`` and, where the run records one, ``free_energy.csv``.

- ``--pfhub`` (runs of ``scene=pfhub_bm3``): PFHub benchmark 3's upload files in
  ``RUN_DIR/pfhub`` (usnistgov/pfhub ``benchmarks/benchmark3.ipynb``, submission guidelines;
  the ``meta.yaml`` layout of the site's ``_data/simulations/*/meta.yaml``):
  ``free_energy.csv`` (time, free_energy), ``solid_fraction.csv`` (time, solid_fraction:
  the notebook's ``int (phi + 1) / 2 dV``, i.e. our ``solid_area``), ``tip_position.csv``
  (time, tip_position at phi = 0.5, and tip_position_phi0), ``phase_field_<t_end>.csv``
  (x, y along the final phi = 0 contour, its longest line, in order) and ``meta.yaml``
  (benchmark 3a version 1, implementation, hardware and cores, wall time, simulated time,
  peak memory, the data files and their columns).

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
import yaml

from sphpf import __version__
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
    if "z" in ds.coords:
        points3 = np.column_stack([ds.x.values[nodes], ds.y.values[nodes], ds.z.values[nodes]])
        cells = [("tetra", ds.tetrahedra.values)] if "tetrahedra" in ds else \
            [("vertex", np.arange(len(nodes))[:, None])]
    else:
        points = np.column_stack([ds.x.values[nodes], ds.y.values[nodes]])
        cells = [("triangle", triangles_inside(points, wall_loops(ds)))]
        points3 = np.column_stack([points, np.zeros(len(points))])  # VTK points are 3D
    fields = snapshot_fields(ds)
    times = ds.t_snapshot.values if "t_snapshot" in ds else np.arange(ds.sizes["snapshot"])
    written = []
    for k in range(ds.sizes["snapshot"]):
        mesh = meshio.Mesh(points3, cells,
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


def write_vti(ds: xr.Dataset, out_dir: Path) -> list[Path]:
    """``phi_fine`` as VTK XML image data (one float32 point array, base64-encoded
    with its byte count ahead of it, as VTK's ``binary`` format reads it)."""
    import base64

    field = ds["phi_fine"]
    spacing = [float(field[f"fine_{a}"].values[1] - field[f"fine_{a}"].values[0])
               for a in "xyz"]
    origin = [float(field[f"fine_{a}"].values[0]) for a in "xyz"]
    nx, ny, nz = field.shape
    # VTK's point order runs x fastest: the [x, y, z] array in Fortran order
    data = np.asarray(field.values, dtype="<f4").ravel(order="F").tobytes()
    payload = base64.b64encode(np.uint32(len(data)).tobytes() + data).decode("ascii")
    extent = f"0 {nx - 1} 0 {ny - 1} 0 {nz - 1}"
    text = ('<?xml version="1.0"?>\n<VTKFile type="ImageData" version="0.1" '
            'byte_order="LittleEndian" header_type="UInt32">\n'
            f'  <ImageData WholeExtent="{extent}" Origin="{" ".join(map(repr, origin))}" '
            f'Spacing="{" ".join(map(repr, spacing))}">\n'
            f'    <Piece Extent="{extent}">\n      <PointData Scalars="phi">\n'
            '        <DataArray type="Float32" Name="phi" format="binary">\n'
            f"{payload}\n        </DataArray>\n      </PointData>\n    </Piece>\n"
            "  </ImageData>\n</VTKFile>\n")
    return [_replace_into(out_dir / "phi_fine.vti", lambda tmp: Path(tmp).write_text(text))]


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


# PFHub's series of benchmark 3 (upload name: (file columns, our variables))
PFHUB_BM3_SERIES = {
    "free_energy": (("free_energy",), ("free_energy",), "Free energy as a function of time"),
    "solid_fraction": (("solid_fraction",), ("solid_area",),
                       "Solid fraction, the integral of (phi + 1) / 2, as a function of time"),
    "tip_position": (("tip_position", "tip_position_phi0"), ("tip_phi05", "tip_phi0"),
                     "Tip position along y = 0 (phi = 0.5 contour; and phi = 0) versus time"),
}


def ordered_contour(ds: xr.Dataset) -> np.ndarray:
    """The final contour's longest line (lines are NaN-separated, longest first)."""
    points = np.column_stack([ds.contour_x.values, ds.contour_y.values])
    breaks = np.flatnonzero(np.isnan(points[:, 0]))
    lines = np.split(points, breaks)
    lines = [line[~np.isnan(line[:, 0])] for line in lines]
    return max(lines, key=len) if lines else np.empty((0, 2))


def _csv(out: Path, name: str, table: pd.DataFrame) -> Path:
    return _replace_into(out / f"{name}.csv", lambda tmp: table.to_csv(tmp, index=False))


def write_pfhub(ds: xr.Dataset, out: Path) -> list[Path]:
    """PFHub benchmark 3's upload files from a ``scene=pfhub_bm3`` result (module doc)."""
    if ds.attrs.get("scene") != "pfhub_bm3":
        raise ValueError(f"--pfhub needs a scene=pfhub_bm3 result, not scene="
                         f"{ds.attrs.get('scene')!r}")
    time = ds.t.values
    written, data = [], []
    for name, (columns, ours, description) in PFHUB_BM3_SERIES.items():
        table = pd.DataFrame({"time": time, **{c: ds[v].values
                                               for c, v in zip(columns, ours, strict=True)}})
        written.append(_csv(out, name, table))
        data.append({"name": name, "url": f"{name}.csv", "description": description,
                     "type": "line",
                     "format": {"type": "csv", "parse": {"time": "number", columns[0]: "number"}},
                     "transform": [{"type": "formula", "expr": "datum.time", "as": "x"},
                                   {"type": "formula", "expr": f"datum.{columns[0]}",
                                    "as": "y"}]})
    t_end = float(time[-1]) if len(time) else 0.0
    contour_name = f"phase_field_{t_end:g}".replace(".", "_")
    line = ordered_contour(ds)
    written.append(_csv(out, contour_name, pd.DataFrame({"x": line[:, 0], "y": line[:, 1]})))
    data.append({"name": contour_name, "url": f"{contour_name}.csv",
                 "description": f"Zero level set of the order parameter at t={t_end:g}.",
                 "type": "line", "format": {"type": "csv", "parse": {"x": "number",
                                                                      "y": "number"}},
                 "transform": [{"type": "formula", "expr": "datum.x", "as": "x"},
                               {"type": "formula", "expr": "datum.y", "as": "y"}]})
    attrs = ds.attrs
    threads = int(attrs.get("numba_threads", 1))
    config = yaml.safe_load(attrs.get("config", "{}")) or {}
    spacing = f"spacing {(config.get('particles') or {}).get('spacing')}"
    band = config.get("narrow_band") or {}
    if band.get("enabled"):  # the interface's resolution is the band's, the heat's coarser
        spacing = f"band spacing {band.get('spacing')}, heat particles {spacing}"
    meta = {
        "metadata": {
            "summary": (f"sphpf {attrs.get('solver')} (explicit Euler, dt = {float(ds.dt):.4g}, "
                        f"{spacing}), Karma-Rappel model, status {attrs.get('status')}; "
                        f"config hash {attrs.get('config_hash')}"),
            "implementation": {"name": "sphpf", "version": attrs.get("sphpf_version",
                                                                     __version__)},
            "hardware": {"cpu_architecture": attrs.get("cpu_architecture", "unknown"),
                         "cpu_model": attrs.get("cpu_model", "unknown"),
                         "acc_architecture": "none",
                         "parallel_model": "threaded" if threads > 1 else "serial",
                         "cores": str(threads), "nodes": "1"},
        },
        "benchmark": {"id": "3a", "version": "1"},
        "data": [
            {"name": "run_time", "values": [{"wall_time": f"{attrs['wall_seconds']:.6g}",
                                             "sim_time": f"{t_end:g}"}]},
            {"name": "memory_usage", "values": [{"unit": "KB",
                                                 "value": str(int(attrs["peak_memory_kb"]))}]},
            *data,
        ],
    }
    text = yaml.safe_dump(meta, sort_keys=False)
    written.append(_replace_into(out / "meta.yaml", lambda tmp: Path(tmp).write_text(text)))
    return written


def export(run_dir: str | os.PathLike, out_dir: str | os.PathLike | None = None,
           pfhub: bool = False) -> list[Path]:
    """Write the VTU/PVD snapshots and the CSV series of ``run_dir``'s result file into
    ``out_dir`` (default ``run_dir/export``), or with ``pfhub`` PFHub benchmark 3's upload
    files (default ``run_dir/pfhub``); return the files written."""
    run_dir = Path(run_dir)
    result = run_dir / RESULT_NAME
    if not result.is_file():
        raise FileNotFoundError(f"{result}: no result file (is {run_dir} a run directory?)")
    out = Path(out_dir) if out_dir is not None else run_dir / ("pfhub" if pfhub else "export")
    out.mkdir(parents=True, exist_ok=True)
    ds = load(result)
    if pfhub:
        return write_pfhub(ds, out)
    written = write_vtu(ds, out) if "snapshot" in ds.dims and snapshot_fields(ds) else []
    if "phi_fine" in ds:
        written += write_vti(ds, out)
    return written + write_csv(ds, out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sphpf.export", description=__doc__.split(
        "\n\n")[0].split(": ", 1)[1])
    parser.add_argument("run_dir", help="a run directory (holding result.nc)")
    parser.add_argument("--out", default=None, help="where to write (default RUN_DIR/export, "
                        "with --pfhub RUN_DIR/pfhub)")
    parser.add_argument("--pfhub", action="store_true", help="PFHub benchmark 3's upload "
                        "files (CSV series, the final contour, meta.yaml) of a pfhub_bm3 run")
    args = parser.parse_args(argv)
    try:
        written = export(args.run_dir, args.out, args.pfhub)
    except (FileNotFoundError, OSError, ValueError) as err:
        print(f"sphpf.export: error: {err}", file=sys.stderr)
        return 2
    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
