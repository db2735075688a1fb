"""Report of study ``irregular_domain`` (paper Figs. 30-31): 7 seeds and a planar front in the
spline domain with a cavity.

    python reports/irregular_domain.py multirun/irregular_domain/<date> [more sweep dirs]

Writes report.md and its figures into the first directory.
"""

from __future__ import annotations

import sys

from sphpf.report import DENDRITE_COLUMNS, Report, fields, read_runs, series, shown, subplots


def main(dirs: list[str]) -> None:
    table = read_runs(*dirs).sort_values("scene.name")
    report = Report(dirs[0], "Irregular domain with a cavity (paper Figs. 30-31)",
                    "Solid fraction = the volume fraction with psi >= 0.5. One row per run.")
    report.table(shown(table, DENDRITE_COLUMNS))
    done = table[table["status"] == "completed"]
    paths = list(done["result"])
    labels = list(done["scene.name"])
    report.figure(fields(paths, labels), "fields",
                  "psi and T at the end (Figs. 30 and 31), the cavity blank and the walls drawn; "
                  + ", ".join(f"{s} solidifies {100 * v:.1f} % of the domain by t = {t:.3g}"
                              for s, v, t in done[["scene.name", "solid final", "t final"]]
                              .to_numpy()) + ".")
    figure, axes = subplots(size=(6.5, 4.5))
    series(axes[0, 0], paths, labels, "solid_fraction")
    rate = done.set_index("scene.name")["solid final"] / done.set_index("scene.name")["t final"]
    report.figure(figure, "solid_fraction",
                  "Mean solidification rate " + ", ".join(f"{v:.3g} per unit time ({k})"
                                                          for k, v in rate.items())
                  + " (the paper shows the fields only).")
    report.write()


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
