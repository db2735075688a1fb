"""Report of study ``pf_parameters`` (paper Fig. 25): the dendrite against the anisotropy mode,
gamma0, the latent heat K and the undercooling.

    python reports/pf_parameters.py multirun/pf_parameters/<date> [more sweep dirs]

Writes report.md and its figures into the first directory.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pandas as pd
import xarray as xr

from sphpf.report import (
    DENDRITE_COLUMNS,
    Report,
    agrees,
    contour_overlay,
    latest,
    read_runs,
    shown,
    subplots,
)

KEYS = ["model.mode", "model.gamma0", "model.latent_heat", "model.undercooling"]


def branching(result: str) -> float:
    """Perimeter of the final 0.5-isocontour over sqrt(4 pi solid area): 1 for a disc, larger
    the more the interface branches (side branches lengthen it at a given solid area)."""
    with xr.open_dataset(result) as ds:
        points = np.column_stack([ds.contour_x.values, ds.contour_y.values])
        area = float(ds.solid_fraction.values[-1] * ds.volume.values.sum())
    steps = np.diff(points, axis=0)
    perimeter = float(np.nansum(np.hypot(steps[:, 0], steps[:, 1])))  # NaN rows split lines
    return perimeter / math.sqrt(4.0 * math.pi * area)


def one_factor(done: pd.DataFrame, key: str, base: dict) -> pd.DataFrame:
    """The runs where every key but ``key`` has its base value, sorted by ``key``."""
    others = np.ones(len(done), dtype=bool)
    for other in KEYS:
        if other != key:
            others &= np.isclose(done[other].to_numpy(float), base[other])
    return done[others].sort_values(key)


def main(dirs: list[str]) -> None:
    table = read_runs(*dirs).sort_values(KEYS)
    table["branching"] = [branching(r) if s == "completed" else np.nan
                          for r, s in zip(table["result"], table["status"], strict=True)]
    report = Report(dirs[0], "Phase-field parameters (paper Fig. 25)",
                    "One factor at a time around the base case (each key's most common "
                    "value). `branching`: perimeter of the final 0.5-isocontour over "
                    "sqrt(4 pi solid area), 1 for a disc. One row per run.")
    report.table(shown(table, KEYS + ["branching", *DENDRITE_COLUMNS]))
    done = table[table["status"] == "completed"]
    base = {key: float(done[key].mode().iloc[0]) for key in KEYS}
    solid, tip = latest(done, "solid"), latest(done)

    modes = one_factor(done, "model.mode", base)
    figure, axes = subplots(1, len(modes), size=(4.0, 4.0))  # one panel a mode: overlaid,
    for ax, (_, run) in zip(axes[0], modes.iterrows(), strict=True):  # the arms cross
        contour_overlay(ax, [run["result"]], [f"{run['arms']:g} arms"],
                        f"mode {run['model.mode']:g}")
    right = int((done["arms"] == done["model.mode"]).sum())
    report.figure(figure, "modes", f"{right} of {len(done)} runs grow as many arms as their "
                  f"mode, {agrees(right == len(done), 'Fig. 25 (mode arms for modes 4-10)')}.")

    figure, axes = subplots(1, 3, size=(4.5, 4.0))
    sentences = []
    claims = {"model.gamma0": (+1, "branching", "finding that a smaller gamma0 suppresses "
                               "side branches"),
              "model.latent_heat": (-1, solid, "finding that a larger K slows the "
                                    "solidification"),
              "model.undercooling": (+1, solid, "finding that a larger undercooling speeds "
                                     "it up")}
    for ax, (key, (sign, column, claim)) in zip(axes[0], claims.items(), strict=True):
        runs = one_factor(done, key, base)
        ax.plot(runs[key], runs[solid], "o-", label=solid)
        ax.set_xlabel(key)
        ax.set_ylabel(solid)
        ax.grid(True, alpha=0.3)
        twin = ax.twinx()
        twin.plot(runs[key], runs["branching"], "s--", color="C1", label="branching")
        twin.set_ylabel("branching", color="C1")
        if len(runs) > 1:
            low, high = runs.iloc[0], runs.iloc[-1]
            sentences.append(
                f"{key} {low[key]:g} -> {high[key]:g}: {solid} {low[solid]:.4g} -> "
                f"{high[solid]:.4g}, {tip} {low[tip]:.4g} -> {high[tip]:.4g}, branching "
                f"{low['branching']:.3g} -> {high['branching']:.3g}, "
                + agrees((high[column] - low[column]) * sign > 0, claim))
    report.figure(figure, "parameters", ("; ".join(sentences) or
                                         "No parameter but the mode varies in this sweep") + ".")
    report.write()


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
