"""Helpers for report scripts: read a sweep directory's result files into a table.

Reads files only (xarray, pandas, YAML); never imports the solver (only the family
registry, for the families' names).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
import yaml

from sphpf.approx import FAMILIES


def result_files(sweep_dir: str | Path) -> list[Path]:
    """Every ``result.nc`` under ``sweep_dir`` (one per job), sorted."""
    files = sorted(Path(sweep_dir).rglob("result.nc"))
    if not files:
        sys.exit(f"no result.nc under {sweep_dir}: run the experiment first")
    return files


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


def method_label(family: str, gamma: float) -> str:
    """The paper's name of a kernel family, with its shape parameter where it has one."""
    spec = FAMILIES.get(family)
    if spec is None:
        return family
    return spec.label + (f" (gamma={gamma:g})" if spec.uses_gamma else "")
