"""Report of study ``shape_parameter`` (paper section 4.2, Fig. 13): the 6-armed dendrite of
RBF-GE and RBF-IMQ over their shape parameter.

    python reports/shape_parameter.py multirun/shape_parameter/<date> [more sweep dirs]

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
    latest,
    read_runs,
    shown,
    spread,
    subplots,
)


def main(dirs: list[str]) -> None:
    table = read_runs(*dirs).sort_values(["kernel.family", "kernel.gamma"])
    report = Report(dirs[0], "The RBF shape parameter and the dendrite (paper Fig. 13)",
                    "One row per run; `arm spread`: (max - min) / mean of the arms' tips.")
    report.table(shown(table, ["kernel.gamma", *DENDRITE_COLUMNS]))
    done = table[table["status"] == "completed"]
    column = latest(done)
    families = list(dict.fromkeys(done["kernel.family"]))
    figure, axes = subplots(1, len(families), size=(6.0, 5.0))
    spreads = {}
    for ax, family in zip(axes[0], families, strict=True):
        runs = done[done["kernel.family"] == family]
        contour_overlay(ax, list(runs["result"]),
                        [f"gamma = {g:g}" for g in runs["kernel.gamma"]], family)
        spreads[family] = spread(runs[column])
    # a spread in the tip comes with a spread in the explicit bound (the Laplacian's
    # spectral radius): a Laplacian whose radius is far too small is an inaccurate one
    bounds = {family: done[done["kernel.family"] == family]["dt"].agg(["min", "max"])
              for family in families}
    report.figure(figure, "contours",
                  "Across the shape parameters the tip (" + column + ") spans " +
                  ", ".join(f"{100 * v:.2f} % ({k})" for k, v in spreads.items()) + ", " +
                  agrees(max(spreads.values()) < 0.02,
                         "Fig. 13 (no notable effect of gamma on the growth)") +
                  "; dt = auto spans " +
                  ", ".join(f"{b['min']:.3g}-{b['max']:.3g} ({k})" for k, b in bounds.items()) +
                  " (a larger bound: a Laplacian with a smaller spectral radius, which "
                  "underestimates the curvature of short waves).")
    report.figure(fields(list(done["result"][:2]),
                         list(done["method"][:2])), "fields",
                  f"psi and T at the end; {int((done['arms'] == done['model.mode']).sum())} of "
                  f"{len(done)} runs grow as many arms as their mode "
                  f"({done['model.mode'].iloc[0]:g}).")
    report.write()


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
