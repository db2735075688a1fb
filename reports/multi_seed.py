"""Report of study ``multi_seed`` (paper Figs. 26-29): 4 seeds in the square with an obstacle,
the solid fraction against time for latent heat K = 1.6, 1.8 and 2.0.

    python reports/multi_seed.py multirun/multi_seed/<date> [more sweep dirs]

Writes report.md and its figures into the first directory.
"""

from __future__ import annotations

import sys

from sphpf.report import (
    DENDRITE_COLUMNS,
    Report,
    agrees,
    fields,
    read_runs,
    series,
    shown,
    subplots,
)


def main(dirs: list[str]) -> None:
    table = read_runs(*dirs, times=(0.1, 0.2, 0.3, 0.4)).sort_values("model.latent_heat")
    report = Report(dirs[0], "Four seeds around an obstacle (paper Figs. 26-29)",
                    "Solid fraction = the volume fraction with psi >= 0.5. One row per run.")
    report.table(shown(table, ["solid 0.3", "solid 0.4", *DENDRITE_COLUMNS]))
    done = table[table["status"] == "completed"]
    paths = list(done["result"])
    labels = [f"K = {k:g}" for k in done["model.latent_heat"]]
    figure, axes = subplots(size=(6.5, 4.5))
    series(axes[0, 0], paths, labels, "solid_fraction")
    axes[0, 0].set_title("solid fraction (Fig. 28)")
    final = done.set_index("model.latent_heat")["solid final"]
    decreasing = bool((final.diff().dropna() < 0).all())
    report.figure(figure, "solid_fraction",
                  f"At t = {done['t final'].min():.3g} the solid fraction is "
                  + ", ".join(f"{v:.4f} (K = {k:g})" for k, v in final.items()) + ", "
                  + agrees(decreasing, "Figs. 28-29 (less solid at larger K)") + ".")
    report.figure(fields(paths, labels), "fields",
                  f"psi and T at the end of each run (Figs. 27 and 29), the obstacle blank; the "
                  f"seeds at K = {final.index[0]:g} cover {100 * final.iloc[0]:.1f} % of the "
                  "domain.")
    report.write()


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
