"""Report of study ``kernels`` (paper section 4.2, Figs. 14-18): every kernel family on the
dendrite at anisotropy modes 4 and 6; mode 4 against the converged tip 2.1062.

    python reports/kernels.py multirun/kernels/<date> [more sweep dirs]

Writes report.md and its figures into the first directory.
"""

from __future__ import annotations

import sys

import numpy as np

from sphpf.report import (
    DENDRITE_COLUMNS,
    REFERENCE_TIP,
    Report,
    agrees,
    contour_overlay,
    fields,
    latest,
    read_runs,
    shown,
    subplots,
)


def gap(by_method, name, base="RBF-GE (gamma=0.01)", column="tip 0.2"):
    """|tip(name) - tip(base)| / tip(base), NaN where either is missing."""
    if name not in by_method.index or base not in by_method.index:
        return np.nan
    return abs(by_method.loc[name, column] - by_method.loc[base, column]) / \
        by_method.loc[base, column]


def main(dirs: list[str]) -> None:
    table = read_runs(*dirs, reference=REFERENCE_TIP).sort_values(["model.mode", "method"])
    table.loc[(table["model.mode"] != 4) | (table["model.theta0"] != 0), "error"] = np.nan
    report = Report(dirs[0], "Kernel families on the dendrite (paper Figs. 14-18)",
                    f"`error`: tip at t = 0.2 against the converged {REFERENCE_TIP} (mode 4 "
                    "only); `arm spread`: (max - min) / mean of the arms' tips at the end; "
                    "wall time split into build, spectrum and time loop. One row per run.")
    report.table(shown(table, DENDRITE_COLUMNS))
    done = table[table["status"] == "completed"]
    modes = sorted(done["model.mode"].unique())
    figure, axes = subplots(1, len(modes), size=(6.5, 5.0))
    for ax, mode in zip(axes[0], modes, strict=True):
        runs = done[done["model.mode"] == mode]
        contour_overlay(ax, list(runs["result"]), list(runs["method"]),
                        f"mode {mode:g}")
    mode = modes[-1]
    by_method = done[done["model.mode"] == mode].set_index("method")
    column = latest(done)
    sph, mls = gap(by_method, "SPH-W", column=column), gap(by_method, "MLS-S4", column=column)
    errors = done[done["error"].notna()].set_index("method")["error"]
    report.figure(figure, "contours",
                  f"At mode {mode:g} the tip of SPH-W ({column}) differs from RBF-GE's "
                  f"by {100 * sph:.2f} % and MLS-S4's by {100 * mls:.2f} %, "
                  f"{agrees(mls < sph, 'Figs. 16-18 (RBF and MLS agree, SPH-W varies more)')}"
                  + (". Against the converged tip at mode 4: " + ", ".join(
                      f"{m} {100 * e:+.2f} %" for m, e in
                      errors.sort_values(key=abs).items()) if len(errors) else "") + ".")
    first = [done[done["model.mode"] == m].iloc[0] for m in modes]
    right = int((done["arms"] == done["model.mode"]).sum())
    report.figure(fields([r["result"] for r in first],
                         [f"{r['method']}, mode {r['model.mode']:g}" for r in first]), "fields",
                  f"{right} of {len(done)} runs grow as many arms as their mode, "
                  f"{agrees(right == len(done), 'finding that every family grows the dendrite')}.")
    report.write()


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
