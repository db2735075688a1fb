"""Report of study ``time_step``: tip and solid fraction against dt for each integrator,
each extrapolated to dt -> 0 from its plain runs (fixed dt, one heat step a step) with its
observed order, and every run's error against the most accurate limit beside its wall time
(sub-cycled and ``dt=adaptive`` runs included).

    python reports/time_step.py multirun/time_step/<date> [more sweep dirs] [--time 0.2]

Writes report.md and its figure into the first directory.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import pandas as pd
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


def run_attrs(path: str) -> dict:
    """What a run recorded of its time stepping: heat substeps (``auto`` resolved), the
    integrator, fixed or adaptive steps and, adaptive, the rejected steps, its explicit
    bound and its Numba threads."""
    with xr.open_dataset(path) as ds:
        a = ds.attrs
        return {"heat substeps": int(a.get("heat_substeps", 1)),
                "integrator": str(a.get("integrator", "euler")),
                "dt mode": str(a.get("dt_mode", "fixed")),
                "order": int(a.get("integrator_order", 1)),
                "rejected": int(a.get("rejected_steps", 0)),
                "bound": float(a.get("dt_bound", math.nan)),
                "threads": int(a.get("numba_threads", -1))}


def relative(value: float) -> str:
    """A relative error as a percentage, or in powers of ten below 1e-4 (an SSP method's
    time error is 1e-6 to 1e-9 of the tip)."""
    return percent(value) if abs(value) >= 1e-4 else f"{value:+.1e}"


def main(dirs, time: float = 0.2) -> None:
    table = read_runs(*dirs, times=(time,))
    table = table[table["status"] == "completed"].copy()
    extra = pd.DataFrame([run_attrs(path) for path in table["result"]], index=table.index)
    table = table.join(extra)
    table["steps"] = table["steps"].astype(int)
    table["dt / bound"] = table["dt"] / table["bound"]
    table = table.sort_values(["order", "dt mode", "heat substeps", "dt"],
                              ascending=[True, False, True, False])
    # the runs a limit is taken from: fixed steps, one heat step a step, per integrator
    plain = (table["heat substeps"] == 1) & (table["dt mode"] == "fixed")
    report = Report(dirs[0], "Time-step convergence",
                    f"tip and solid fraction at t = {time:g} against dt for each integrator "
                    "(`solver.integrator`); each integrator's plain runs (fixed dt, one heat "
                    "step a step) give its observed order and its dt -> 0 limit "
                    "(Richardson); `error`: each run against the limit of the highest-order "
                    "integrator present (the most accurate); `dt=adaptive` runs list their "
                    "accepted and rejected steps; `dt / bound`: the step against the explicit "
                    "bound; wall time = build + spectrum + time loop (+ setup), the "
                    "discretization shared through the cache, with `threads` Numba threads.")
    limits = {}
    for integrator, group in table[plain].groupby("integrator", sort=False):
        limits[integrator] = {name: richardson(group["dt"], group[f"{name} {time:g}"])
                              for name in QUANTITIES}
    orders = dict(zip(table["integrator"], table["order"], strict=True))
    best = max(limits, key=orders.get) if limits else None
    for name in QUANTITIES:
        reference = limits[best][name][0] if best else math.nan
        table[f"{name} error"] = table[f"{name} {time:g}"] / reference - 1.0
    columns = ["integrator", "dt mode", "heat substeps", "dt", "dt / bound", "steps",
               "rejected", f"tip {time:g}", "tip error", f"solid {time:g}", "solid error",
               "threads", "wall_s", "loop_s"]
    report.table(table[[c for c in columns if c in table]], floatfmt=".7g")
    sentences = []
    for integrator, limit in limits.items():
        (tip0, tip_order), (solid0, solid_order) = limit["tip"], limit["solid"]
        runs = table[plain & (table["integrator"] == integrator)]
        coarse = runs.iloc[0]
        sentences.append(
            f"{integrator}, from {len(runs)} plain runs: tip({time:g}) -> {tip0:.6g} (observed "
            f"order {tip_order:.2f}), solid fraction -> {solid0:.6g} (order {solid_order:.2f});"
            f" its largest dt ({coarse['dt']:.4g}) is {relative(coarse['tip error'])} in tip "
            f"and {relative(coarse['solid error'])} in solid fraction.")
    figure, axes = subplots(1, 2, size=(5.4, 4.4))
    for (integrator, mode, substeps), group in table.groupby(
            ["integrator", "dt mode", "heat substeps"], sort=False):
        label = integrator + (f", {substeps} heat steps a step" if substeps > 1 else "") + \
            (", adaptive" if mode == "adaptive" else "")
        style = "s--" if mode == "adaptive" else "o-"
        axes[0, 0].plot(group["dt"], group[f"tip {time:g}"], style, label=label)
        axes[0, 1].loglog(group["wall_s"], group["tip error"].abs(), style, label=label)
    if best:
        axes[0, 0].axhline(limits[best]["tip"][0], color="0.5", ls="--", lw=0.8,
                           label=f"dt -> 0 ({best})")
    axes[0, 0].set(xlabel="dt (adaptive: its cap)", ylabel=f"tip({time:g})", xlim=(0, None))
    axes[0, 1].set(xlabel="wall time [s]", ylabel=f"|tip({time:g}) error|")
    for ax in axes.ravel():
        ax.legend(fontsize=7)
    report.figure(figure, "time_step", " ".join(sentences))
    report.write()


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dirs", nargs="+")
    parser.add_argument("--time", type=float, default=0.2)
    args = parser.parse_args()
    main(args.dirs, args.time)
