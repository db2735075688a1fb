"""Report of study ``time_step``: tip and solid fraction against dt, extrapolated to
dt -> 0 from the plain runs (one heat step a step), and every run's error against that
beside its wall time (sub-cycled runs included).

    python reports/time_step.py multirun/time_step/<date> [more sweep dirs] [--time 0.2]

Writes report.md and its figure into the first directory.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import xarray as xr

from sphpf.report import Report, percent, read_runs, subplots

QUANTITIES = ("tip", "solid")


def richardson(dt, values) -> tuple[float, float]:
    """``(value at dt -> 0, observed order)`` from runs at decreasing ``dt``: the order from
    the three finest when their dt ratios agree, else 1 (forward Euler's); the limit from
    the two finest, ``f_fine + (f_fine - f_coarse) / (r^p - 1)``."""
    order = np.argsort(dt)[::-1]
    dt, values = np.asarray(dt, float)[order], np.asarray(values, float)[order]
    if len(dt) < 2:
        return math.nan, math.nan
    p = 1.0
    if len(dt) >= 3:
        ratios = dt[-3:-1] / dt[-2:]
        steps = np.diff(values[-3:])
        if np.isclose(ratios[0], ratios[1], rtol=1e-6) and steps[1] != 0 and \
                steps[0] / steps[1] > 0:
            p = math.log(steps[0] / steps[1]) / math.log(ratios[0])
    ratio = dt[-2] / dt[-1]
    return float(values[-1] + (values[-1] - values[-2]) / (ratio**p - 1.0)), p


def heat_substeps(path: str) -> int:
    """The heat substeps a run took (recorded: ``solver.heat_substeps=auto`` resolved)."""
    with xr.open_dataset(path) as ds:
        return int(ds.attrs.get("heat_substeps", 1))


def main(dirs, time: float = 0.2) -> None:
    table = read_runs(*dirs, times=(time,))
    table = table[table["status"] == "completed"].copy()
    table["heat substeps"] = [heat_substeps(path) for path in table["result"]]
    table["steps"] = table["steps"].astype(int)
    table = table.sort_values(["heat substeps", "dt"], ascending=[True, False])
    plain = table["heat substeps"] == 1  # the runs the limit is taken from
    report = Report(dirs[0], "Time-step convergence",
                    f"tip and solid fraction at t = {time:g} against dt; `... 0`: extrapolated "
                    "to dt -> 0 from the plain runs (one heat step a step) with the observed "
                    "order; `error`: each run against that; wall time = build + spectrum + "
                    "time loop (+ setup), the discretization shared through the cache.")
    limits = {}
    for name in QUANTITIES:
        limits[name] = richardson(table.loc[plain, "dt"], table.loc[plain, f"{name} {time:g}"])
        table[f"{name} error"] = table[f"{name} {time:g}"] / limits[name][0] - 1.0
    columns = ["method", "heat substeps", "scene.dt_safety", "dt", "steps", f"tip {time:g}",
               "tip error", f"solid {time:g}", "solid error", "wall_s", "loop_s"]
    report.table(table[[c for c in columns if c in table]])
    (tip0, tip_order), (solid0, solid_order) = limits["tip"], limits["solid"]
    coarse = table[plain].iloc[0] if plain.any() else None
    sentence = (f"From {int(plain.sum())} plain runs: tip({time:g}) -> {tip0:.6g} (observed order "
                f"{tip_order:.2f}), solid fraction -> {solid0:.6g} (order {solid_order:.2f})"
                + (f"; the largest dt ({coarse['dt']:.4g}) is {percent(coarse['tip error'])} "
                   f"in tip and {percent(coarse['solid error'])} in solid fraction"
                   if coarse is not None else "") + ".")
    figure, axes = subplots(1, 2, size=(5.4, 4.4))
    for substeps, group in table.groupby("heat substeps"):
        label = f"{substeps} heat step{'s' if substeps > 1 else ''} a step"
        axes[0, 0].plot(group["dt"], group[f"tip {time:g}"], "o-", label=label)
        axes[0, 1].loglog(group["wall_s"], group["tip error"].abs(), "o-", label=label)
    axes[0, 0].axhline(tip0, color="0.5", ls="--", lw=0.8, label="dt -> 0")
    axes[0, 0].set(xlabel="dt", ylabel=f"tip({time:g})", xlim=(0, None))
    axes[0, 1].set(xlabel="wall time [s]", ylabel=f"|tip({time:g}) error|")
    for ax in axes.ravel():
        ax.legend(fontsize=8)
    report.figure(figure, "time_step", sentence)
    report.write()


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dirs", nargs="+")
    parser.add_argument("--time", type=float, default=0.2)
    args = parser.parse_args()
    main(args.dirs, args.time)
