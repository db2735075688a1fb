"""Report of study ``speed_vs_error``: wall time (build, spectrum, time loop) against the
error of tip(0.2) relative to the converged reference, every method a curve over its
resolutions, the Pareto front marked.

    python reports/speed_vs_error.py multirun/speed_vs_error/<date> [more sweep dirs]
        [--reference 2.1062] [--target MLS-S4] [--time 0.2]

Writes report.md and its figures into the first directory.
"""

from __future__ import annotations

import argparse

import numpy as np

from sphpf.report import (
    DENDRITE_COLUMNS,
    REFERENCE_TIP,
    Report,
    curves,
    pareto_front,
    percent,
    read_runs,
    shown,
    subplots,
)

# cost of an explicit 2D run against spacing h: nodes ~ h^-2 and steps ~ h^-2 (dt ~ h^2)
COST_ORDER = 4.0


def cost_at(group, error: float) -> tuple[float, float, str]:
    """(spacing, wall seconds) at which a method reaches |error|: the cheapest run that does;
    else |error| ~ h^order fitted over its three finest runs and extrapolated to the spacing
    that reaches it, the wall time scaled from its finest run as h^-COST_ORDER (a fit of the
    wall times themselves follows the fixed start-up cost of the coarse runs)."""
    reached = group[group["error"].abs() <= error]
    if len(reached):
        best = reached.loc[reached["wall_s"].idxmin()]
        return best["particles.spacing"], best["wall_s"], "measured"
    finest = group.sort_values("particles.spacing").head(3)
    if len(finest) < 2 or np.ptp(finest["particles.spacing"]) == 0:
        return np.nan, np.nan, "too few runs"
    order = np.polyfit(np.log(finest["particles.spacing"].to_numpy(float)),
                       np.log(finest["error"].abs().to_numpy(float)), 1)[0]
    if order <= 0:
        return np.nan, np.nan, "not converging"
    run = finest.iloc[0]
    spacing = run["particles.spacing"] * (error / abs(run["error"])) ** (1.0 / order)
    wall = run["wall_s"] * (run["particles.spacing"] / spacing) ** COST_ORDER
    return float(spacing), float(wall), f"extrapolated: order {order:.2f} in h, cost ~ h^-4"


def main(dirs, reference, target, time) -> None:
    table = read_runs(*dirs, reference=reference, ref_time=time)
    table = table[table["status"] == "completed"].sort_values(["method", "particles.spacing"])
    table = table[table["error"].notna()]
    report = Report(dirs[0], "Speed against error on the dendrite",
                    f"`error`: tip at t = {time:g} against {reference:g}; wall time = build + "
                    "spectrum + time loop (+ setup); one row per run. Measured on the machine "
                    "that ran the sweep, Numba threads as each result's `numba_threads`.")
    report.table(shown(table, ["particles.spacing", *DENDRITE_COLUMNS]))
    front = pareto_front(table["wall_s"], table["error"])
    figure, axes = subplots(1, 2, size=(6.0, 4.6))
    curves(axes[0, 0], table, "wall_s", "error", front=front)
    axes[0, 0].set_title(f"|tip({time:g}) error| against wall time")
    curves(axes[0, 1], table, "particles.spacing", "loop_s")
    axes[0, 1].set_title("time-loop seconds against spacing")
    goal = table[table["method"] == target]
    if len(goal):
        run = goal.loc[goal["particles.spacing"].idxmin()]
        error = abs(run["error"])
        parts = []
        for name in ("FD 9-point", "FD 5-point"):
            group = table[table["method"] == name]
            spacing, wall, how = cost_at(group, error) if len(group) else (np.nan,) * 2 + ("",)
            parts.append(f"{name} needs spacing {spacing:.3g} and {wall:.3g} s ({how}, "
                         f"{wall / run['wall_s']:.3g}x)")
        sentence = (f"{target} reaches |error| {percent(error)[1:]} at spacing "
                    f"{run['particles.spacing']:g} in {run['wall_s']:.3g} s; to match it "
                    + "; ".join(parts) + ". Pareto front: "
                    + ", ".join(f"{m} at {s:g}" for m, s in
                                table[front][["method", "particles.spacing"]].to_numpy()) + ".")
    else:
        sentence = "Pareto front: " + ", ".join(sorted(set(table[front]["method"]))) + "."
    report.figure(figure, "speed_vs_error", sentence)
    report.write()


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dirs", nargs="+")
    parser.add_argument("--reference", type=float, default=REFERENCE_TIP)
    parser.add_argument("--target", default="MLS-S4", help="the method whose finest error FD "
                        "is asked to match")
    parser.add_argument("--time", type=float, default=0.2)
    args = parser.parse_args()
    main(args.dirs, args.reference, args.target, args.time)
