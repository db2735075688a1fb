"""Report of study ``diffusion_1d`` (paper Eqs. 96-98, Fig. 12): the meshfree solution of the
1D heat equation against finite differences and the exact series, per family and wall ghost.

    python reports/diffusion_1d.py multirun/diffusion_1d/<date> [more sweep dirs]

Writes report.md and its figures into the first directory.
"""

from __future__ import annotations

import sys

from sphpf.io import load
from sphpf.report import Report, agrees, read_runs, shown, subplots

TIMES = (10.0, 50.0, 100.0, 500.0)
PAPER = "RBF-GE (gamma=0.01)"  # the paper's Fig. 12


def main(dirs: list[str]) -> None:
    table = read_runs(*dirs, times=TIMES)
    table = table[table["scene.name"] == "diffusion_1d"].sort_values(["scene.boundary",
                                                                       "method"])
    last = f"error {TIMES[-1]:g}"
    columns = ["vs FD", *(f"error {t:g}" for t in TIMES), f"error FD {TIMES[-1]:g}", "dt",
               "steps", "wall_s"]
    report = Report(dirs[0], "Diffusion on a bar (paper Eqs. 96-98, Fig. 12)",
                    "f_t = f_xx on [0, 50], f(0) = 1, zero flux at 50, dx = 0.5. `error t`: max "
                    "|f - f_exact| at time t; `error FD`: the same for 3-point FD with the same "
                    "time scheme; `vs FD`: max |f - f_FD| over the recorded times. One row per "
                    "run.")
    report.table(shown(table, columns))

    mirror = table[table["scene.boundary"] == "mirror"] if "scene.boundary" in table else table
    pick = mirror[mirror["method"] == PAPER]
    run = (pick if len(pick) else mirror).iloc[0]
    ds = load(run["result"])
    figure, axes = subplots(size=(7.0, 4.4))
    ax = axes[0, 0]
    for k, t in enumerate(ds.time.values):
        ax.plot(ds.x.values, ds.f.values[k], "-", color=f"C{k}", label=f"t = {t:g}")
        ax.plot(ds.x.values, ds.f_fd.values[k], "--", color=f"C{k}")
    ax.set_xlabel("x")
    ax.set_ylabel("f")
    ax.set_title(f"{run['method']} (solid) and FD (dashed)")
    ax.legend(fontsize=7)
    report.figure(figure, "profiles",
                  f"{run['method']} with {run.get('scene.boundary', 'mirror')} ghosts stays "
                  f"within {run['vs FD']:.2g} of FD at every time (max error against the exact "
                  f"solution {run[last]:.2g} at t = {TIMES[-1]:g}, FD's "
                  f"{run[f'error FD {TIMES[-1]:g}']:.2g}), "
                  f"{agrees(run['vs FD'] < 0.01, 'Fig. 12 (excellent agreement with FD)')}.")

    figure, axes = subplots(size=(7.0, 4.4))
    ax = axes[0, 0]
    labels = [f"{m}, {b}" for m, b in zip(table["method"], table.get("scene.boundary",
                                                                      ["mirror"] * len(table)),
                                          strict=True)]
    ax.barh(labels, table[last].clip(lower=1e-16))
    ax.axvline(float(table[f"error FD {TIMES[-1]:g}"].iloc[0]), color="k", ls="--", label="FD")
    ax.set_xscale("log")
    ax.set_xlabel(f"max |f - f_exact| at t = {TIMES[-1]:g}")
    ax.legend()
    ax.tick_params(axis="y", labelsize=7)
    ratio = table[last] / table[f"error FD {TIMES[-1]:g}"]
    boundaries = table.get("scene.boundary", "mirror")
    spans = "; ".join(f"{b} ghosts: {ratio[boundaries == b].min():.3g}x to "
                      f"{ratio[boundaries == b].max():.3g}x FD's error"
                      for b in sorted(set(boundaries)))
    within = int((ratio <= 2).sum())
    report.figure(figure, "errors",
                  f"At t = {TIMES[-1]:g}, {within} of {len(table)} runs are within 2x FD's "
                  f"error ({spans}): the wall ghost, not the kernel family, sets the error, "
                  "as Brookshaw's Laplacian on a lattice is central differences whatever the "
                  "kernel; the paper shows RBF-GE only.")
    report.write()


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
