"""Report of study ``grid_anisotropy`` (paper section 4.3, Figs. 19-22): the tip at theta0 = 45
against 0 degrees, for FD (5- and 9-point) and for particles.

    python reports/grid_anisotropy.py multirun/grid_anisotropy/<date> [more sweep dirs]

Writes report.md and its figures into the first directory.
"""

from __future__ import annotations

import sys

import pandas as pd

from sphpf.report import (
    DENDRITE_COLUMNS,
    REFERENCE_TIP,
    Report,
    agrees,
    contour_overlay,
    fields,
    latest,
    percent,
    read_runs,
    shown,
    subplots,
)


def main(dirs: list[str]) -> None:
    table = read_runs(*dirs, reference=REFERENCE_TIP).sort_values(["method", "model.theta0"])
    report = Report(dirs[0], "Grid-induced anisotropy (paper Figs. 19-22)",
                    f"`error`: tip at t = 0.2 against the converged {REFERENCE_TIP} (theta0 = 0); "
                    "the tip is measured along the preferred directions, so a method without "
                    "grid anisotropy gives the same tip at 0 and 45 degrees. One row per run.")
    report.table(shown(table, DENDRITE_COLUMNS))
    done = table[table["status"] == "completed"]
    column = latest(done)
    rows = []
    for name, group in done.groupby("method", sort=False):
        tips = group.set_index("model.theta0")[column]
        if {0.0, 45.0} <= set(tips.index):
            rows.append({"method": name, "tip 0 deg": tips[0.0], "tip 45 deg": tips[45.0],
                         "45 vs 0": (tips[45.0] - tips[0.0]) / tips[0.0]})
    shifts = pd.DataFrame(rows)
    report.text(f"Orientation ({column}):\n\n" + shifts.assign(
        **{"45 vs 0": shifts["45 vs 0"].map(percent)}).to_markdown(index=False, floatfmt=".4f"))

    figure, axes = subplots(1, len(shifts), size=(4.8, 4.6))
    for ax, name in zip(axes[0], shifts["method"], strict=True):
        runs = done[done["method"] == name]
        contour_overlay(ax, list(runs["result"]),
                        [f"theta0 = {t:g}" for t in runs["model.theta0"]], name,
                        rotate=list(-runs["model.theta0"]))
    by = shifts.set_index("method")["45 vs 0"].abs()
    grid = by[by.index.str.startswith("FD 5")]
    particles = by[~by.index.str.startswith("FD")]
    ratio = grid.max() / particles.max() if len(grid) and len(particles) else float("nan")
    report.figure(figure, "contours",
                  "The 45-degree contours turned back onto the 0-degree ones: theta0 = 45 moves "
                  "the tip by " + ", ".join(f"{percent(v)} ({m})" for m, v in
                                            shifts.set_index("method")["45 vs 0"].items()) +
                  f"; the 5-point grid's shift is {ratio:.3g}x the particles' largest, "
                  + agrees(ratio > 3, "Figs. 20 and 22 (the grid moves the tips, particles "
                           "do not)") + ".")
    zero = [done[done["method"] == m].iloc[0] for m in shifts["method"]]
    report.figure(fields([r["result"] for r in zero],
                         [f"{r['method']}, {r['model.theta0']:g} deg" for r in zero]), "fields",
                  f"psi and T at the end (Figs. 19 and 21); {int((done['arms'] == 4).sum())} of "
                  f"{len(done)} runs have 4 arms.")
    report.write()


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
