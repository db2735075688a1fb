"""A sweep's result files as one pandas table, one row per run.

A run is a directory with a ``result.nc``, or one that a refused or failed run left with
``error.txt`` (its row carries the message in ``status``), or one SLURM killed (its row says
so: ``killed by SLURM: TIMEOUT ...``, :mod:`sphpf.report.cluster`). Every row has the run's
resolved config (flattened, dotted keys), ``method`` (the kernel family on particles, the
stencil on the FD grid), ``status`` and ``wall_s``, and the numbers its scene records: tips,
velocities and solid fractions at the requested times for the dendrite scenes, the errors of
Eq. 95 for ``peaks``, the errors against the exact series for ``diffusion_1d``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
import yaml

from sphpf.approx import FAMILIES
from sphpf.report.cluster import slurm_end

DENDRITE_SCENES = ("seed", "multi_seed", "planar")
# the columns a dendrite study's table shows (those its runs have)
DENDRITE_COLUMNS = ["tip 0.1", "tip 0.2", "velocity 0.2", "solid 0.1", "solid 0.2", "error",
                    "t final", "tip final", "solid final",
                    "arms", "arm spread", "nodes", "steps", "dt", "build_s", "spectrum_s",
                    "loop_s", "wall_s"]
REFERENCE_TIP = 2.1062  # converged FD tip at t = 0.2, theta0 = 0, mode 4 (fd_study.md)
RESULT = "result.nc"


def result_files(sweep_dir: str | Path) -> list[Path]:
    """Every ``result.nc`` under ``sweep_dir`` (one per job), sorted."""
    files = sorted(Path(sweep_dir).rglob(RESULT))
    if not files:
        sys.exit(f"no result.nc under {sweep_dir}: run the experiment first")
    return files


def run_dirs(*sweep_dirs: str | Path) -> list[Path]:
    """Every run directory under the sweep directories: those with a result file, those a
    failed run left with ``error.txt``, and those Hydra started (``.hydra/``) whose process
    was killed before it wrote either (by SLURM: :mod:`sphpf.report.cluster`), sorted."""
    found = {p.parent for d in sweep_dirs for name in (RESULT, "error.txt")
             for p in Path(d).rglob(name)}
    found |= {p.parent.parent for d in sweep_dirs for p in Path(d).rglob(".hydra/hydra.yaml")}
    if not found:
        sys.exit(f"no runs under {', '.join(map(str, sweep_dirs))}: run the experiment first")
    return sorted(found)


def scalar_table(sweep_dir: str | Path) -> pd.DataFrame:
    """One row per run: the run's resolved config (flattened, dotted keys) and every scalar
    variable of its result file. Runs that failed left no result.nc and are absent."""
    rows = []
    for path in result_files(sweep_dir):
        with xr.open_dataset(path) as ds:
            config = pd.json_normalize(yaml.safe_load(ds.attrs["config"])).iloc[0].to_dict()
            row = {**config, "path": str(path.parent), "wall_seconds": ds.attrs["wall_seconds"]}
            for name, var in ds.data_vars.items():
                if var.ndim == 0:
                    row[name] = var.item()
            rows.append(row)
    return pd.DataFrame(rows)


def observed_order(spacing, error) -> float:
    """Slope of log(error) against log(spacing), the observed convergence order."""
    spacing, error = np.asarray(spacing, float), np.asarray(error, float)
    if len(spacing) < 2 or np.any(error <= 0):
        return float("nan")
    return float(np.polyfit(np.log(spacing), np.log(error), 1)[0])


def family_label(family: str) -> str:
    """The paper's name of a kernel family (the name itself if it is not registered)."""
    spec = FAMILIES.get(family)
    return family if spec is None else spec.label


def method_label(family: str, gamma: float) -> str:
    """The paper's name of a kernel family, with its shape parameter where it has one."""
    spec = FAMILIES.get(family)
    if spec is None:
        return family
    return spec.label + (f" (gamma={gamma:g})" if spec.uses_gamma else "")


def method(config: dict) -> str:
    """What computed a run: ``FD 5-point`` / ``FD 9-point`` on the grid, else the kernel."""
    if config.get("solver", {}).get("name") == "fd":
        return f"FD {config['solver']['laplacian']}-point"
    kernel = config.get("kernel", {})
    return method_label(kernel.get("family", "?"), kernel.get("gamma", float("nan")))


def at(ds: xr.Dataset, name: str, t: float) -> float:
    """``name(time)`` linearly interpolated to ``t``; NaN outside the record."""
    times = ds.t.values
    if not len(times) or t > times[-1] + 1e-9:
        return float("nan")
    return float(np.interp(t, times, ds[name].values))


def dendrite_numbers(ds: xr.Dataset, times, reference: float | None, ref_time: float) -> dict:
    """Tips, velocities and solid fractions at ``times``, the arms' spread (max - min) / mean
    at the end (0 for a symmetric dendrite), the split of the wall time (build of
    the discretization, its spectrum, the time loop; FD has no build), steps, dt, arms."""
    row = {"steps": int(ds.attrs.get("steps", -1)), "dt": float(ds.dt),
           "nodes": int(ds.sizes["node"]), "arms": int(ds.attrs.get("arm_count", -1))}
    for t in times:
        row[f"tip {t:g}"] = at(ds, "tip_distance", t)
        row[f"velocity {t:g}"] = at(ds, "tip_velocity", t)
        row[f"solid {t:g}"] = at(ds, "solid_fraction", t)
    row["t final"] = float(ds.t.values[-1]) if len(ds.t) else np.nan
    row["tip final"] = float(ds.tip_distance.values[-1]) if len(ds.t) else np.nan
    row["solid final"] = float(ds.solid_fraction.values[-1]) if len(ds.t) else np.nan
    arms = ds.tip_distance_arm.values[-1] if ds.tip_distance_arm.size else np.empty(0)
    row["arm spread"] = float(np.ptp(arms) / np.mean(arms)) if len(arms) and \
        np.isfinite(arms).all() else np.nan
    loop = ds.attrs.get("loop_seconds")
    if loop is None and ds.attrs.get("steps_per_second"):
        loop = row["steps"] / ds.attrs["steps_per_second"]
    row["build_s"] = float(ds.attrs.get("build_seconds", 0.0 if ds.attrs.get("solver") == "fd"
                                        else np.nan))
    row["spectrum_s"] = float(ds.attrs.get("spectrum_seconds", 0.0 if
                                           ds.attrs.get("solver") == "fd" else np.nan))
    row["loop_s"] = float(loop) if loop is not None else np.nan
    if reference is not None:
        row["error"] = (at(ds, "tip_distance", ref_time) - reference) / reference
    return row


def diffusion_numbers(ds: xr.Dataset, times) -> dict:
    """Largest |f - f_exact| of the meshfree and FD solutions at ``times`` (recorded ones), and
    the largest |f - f_FD| over every recorded time (``vs FD``)."""
    row = {"steps": int(ds.attrs["steps"]), "dt": float(ds.dt),
           "vs FD": float(np.abs(ds.f.values - ds.f_fd.values).max())}
    for t in times:
        hit = np.flatnonzero(np.isclose(ds.time.values, t))
        row[f"error {t:g}"] = float(ds.max_abs_error.values[hit[0]]) if len(hit) else np.nan
        row[f"error FD {t:g}"] = float(ds.max_abs_error_fd.values[hit[0]]) if len(hit) \
            else np.nan
    return row


def scalar_numbers(ds: xr.Dataset) -> dict:
    return {name: var.item() for name, var in ds.data_vars.items() if var.ndim == 0}


def failed_row(run: Path) -> dict:
    """A run that left no result file: its config from Hydra's ``.hydra/config.yaml`` (when
    there is one) and its message."""
    config = {}
    saved = run / ".hydra" / "config.yaml"
    if saved.is_file():
        from omegaconf import OmegaConf

        try:
            config = OmegaConf.to_container(OmegaConf.load(saved), resolve=True)
        except Exception:  # unresolvable interpolations: keep the raw text's keys
            config = yaml.safe_load(saved.read_text()) or {}
    error = (run / "error.txt").read_text().strip() if (run / "error.txt").is_file() else ""
    return {"config": config, "status": with_slurm_end(run, error) or "no result file",
            "wall_s": np.nan}


def with_slurm_end(run: Path, status: str) -> str:
    """``status`` with what SLURM did to the run where it ended it: the reason alone for a run
    that left nothing (``status`` empty), appended to a stop its process recorded (SLURM's
    SIGTERM: ``interrupted ... by SIGTERM``)."""
    if status and "SIGTERM" not in status:
        return status
    end = slurm_end(run)
    if end is None or (status and not end.startswith("killed")):
        return status
    return f"{status} ({end})" if status else end


def read_runs(*sweep_dirs: str | Path, times=(0.1, 0.2), reference: float | None = None,
              ref_time: float = 0.2) -> pd.DataFrame:
    """One row per run under ``sweep_dirs`` (see the module docstring). ``reference``: the
    study's reference tip distance at ``ref_time``; the relative error lands in ``error``.
    The config columns are listed in ``table.attrs['config_columns']``."""
    rows, config_columns = [], set()
    for run in run_dirs(*sweep_dirs):
        path = run / RESULT
        if path.is_file():
            with xr.open_dataset(path) as ds:
                config = yaml.safe_load(ds.attrs["config"])
                scene = ds.attrs.get("scene", "?")
                row = {"status": with_slurm_end(run, ds.attrs.get("status", "completed")),
                       "wall_s": float(ds.attrs["wall_seconds"]),
                       "cpu_s": float(ds.attrs.get("cpu_seconds", np.nan))}
                if scene in DENDRITE_SCENES:
                    row.update(dendrite_numbers(ds, times, reference, ref_time))
                elif scene == "diffusion_1d":
                    row.update(diffusion_numbers(ds, times))
                else:
                    row.update(scalar_numbers(ds))
        else:
            failed = failed_row(run)
            config, row = failed.pop("config"), failed
        flat = pd.json_normalize(config).iloc[0].to_dict() if config else {}
        config_columns |= set(flat) - set(row)  # dt, steps: the run's own numbers win
        rows.append({"run": run.name, "path": str(run), "result": str(run / RESULT),
                     "method": method(config), **flat, **row})
    table = pd.DataFrame(rows)
    table.attrs["config_columns"] = sorted(config_columns)
    return table


def swept_keys(table: pd.DataFrame) -> list[str]:
    """The config keys that differ between the runs, less those ``method`` already names
    (kernel and solver keys, the shape parameter)."""
    keys = []
    for key in table.attrs.get("config_columns", []):
        if key.startswith(("kernel.", "solver.")) or key in ("gamma", "path", "result"):
            continue
        values = table[key].map(lambda v: repr(v) if isinstance(v, (list, dict)) else v)
        if values.nunique(dropna=False) > 1:
            keys.append(key)
    return keys


def shown(table: pd.DataFrame, columns: list[str]) -> pd.DataFrame:
    """``method``, the swept keys and ``columns`` (those present and not all NaN: a short
    sweep has no t = 0.2), for ``report.md``."""
    keep = ["method", *swept_keys(table), *columns, "status"]
    keep = [c for c in dict.fromkeys(keep) if c in table.columns and table[c].notna().any()]
    return table[keep]


def latest(table: pd.DataFrame, name: str = "tip", t: float = 0.2) -> str:
    """``'<name> <t>'`` where every completed run reached ``t``, else ``'<name> final'``
    (the last record: short sweeps)."""
    column = f"{name} {t:g}"
    done = table[table["status"] == "completed"]
    return column if column in done and done[column].notna().all() else f"{name} final"


def spread(values) -> float:
    """(max - min) / mean of ``values``."""
    values = np.asarray(values, float)
    return float(np.ptp(values) / np.mean(values)) if len(values) else float("nan")


def pareto_front(cost, error) -> np.ndarray:
    """Mask of the runs no other run beats on both cost and |error| (the Pareto front)."""
    cost, error = np.asarray(cost, float), np.abs(np.asarray(error, float))
    ok = np.isfinite(cost) & np.isfinite(error)
    front = np.zeros(len(cost), bool)
    for i in np.flatnonzero(ok):
        beaten = ok & (cost <= cost[i]) & (error <= error[i]) & \
            ((cost < cost[i]) | (error < error[i]))
        front[i] = not beaten.any()
    return front
