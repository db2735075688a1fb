"""Report of study ``particle_distribution`` (paper Fig. 23): the dendrite on lattice, mesh
and relaxed random particles, and the symmetry of its arms.

    python reports/particle_distribution.py multirun/particle_distribution/<date> [more dirs]

Writes report.md and its figures into the first directory.
"""

from __future__ import annotations

import sys

from sphpf.report import (
    DENDRITE_COLUMNS,
    Report,
    agrees,
    contour_overlay,
    fields,
    read_runs,
    shown,
    subplots,
)


def main(dirs: list[str]) -> None:
    table = read_runs(*dirs).sort_values(["model.mode", "particles.distribution",
                                          "particles.relax"])
    table["particles"] = table["particles.distribution"].where(
        table["particles.relax"].fillna(0) == 0, "random, relaxed")
    report = Report(dirs[0], "Particle distribution and the dendrite's symmetry (paper Fig. 23)",
                    "`arm spread`: (max - min) / mean of the arms' tips at the end, 0 for a "
                    "symmetric dendrite. One row per run.")
    report.table(shown(table, ["particles", *DENDRITE_COLUMNS]))
    done = table[table["status"] == "completed"]
    modes = sorted(done["model.mode"].unique())
    figure, axes = subplots(1, len(modes), size=(6.0, 5.0))
    for ax, mode in zip(axes[0], modes, strict=True):
        runs = done[done["model.mode"] == mode]
        contour_overlay(ax, list(runs["result"]), list(runs["particles"]),
                        f"mode {mode:g}")
    by = done.groupby("particles")["arm spread"].mean()
    structured = by.drop("random, relaxed", errors="ignore")
    random = by.get("random, relaxed", float("nan"))
    report.figure(figure, "contours",
                  "Mean arm spread: " + ", ".join(f"{100 * v:.2f} % ({k})" for k, v in
                                                  by.items()) + "; random particles are "
                  f"{random / structured.max():.3g}x the least symmetric structured set, "
                  + agrees(random > structured.max(),
                           "Fig. 23 (random particles lose the symmetry)") + ".")
    first = done.drop_duplicates("particles")
    report.figure(fields(list(first["result"]),
                         [f"{d}, mode {m:g}" for d, m in zip(first["particles"],
                                                             first["model.mode"], strict=True)]),
                  "fields", f"psi and T at the end on each distribution; "
                  f"{int((done['arms'] == done['model.mode']).sum())} of {len(done)} runs grow "
                  "as many arms as their mode.")
    report.write()


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
