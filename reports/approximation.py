"""Report of study ``approximation`` (paper section 4.1, Figs. 9-11): the errors of Eq. 95 of
df/dx and df/dy of the peaks function and the interpolants' build time, against the number of
particles, per family and shape parameter.

    python reports/approximation.py multirun/approximation/<date> [more sweep dirs]

Writes report.md and its figures into the first directory.
"""

from __future__ import annotations

import sys

import numpy as np

from sphpf.report import Report, agrees, curves, pareto_front, read_runs, shown, subplots

COLUMNS = ["n_particles", "rel_error_dfdx", "rel_error_dfdy", "rel_error_f", "build_seconds",
           "max_condition", "wall_s"]


def error_at(table, method, n, column="rel_error_dfdx"):
    hit = table[(table["method"] == method) & (table["n_particles"] == n)]
    return float(hit[column].iloc[0]) if len(hit) else np.nan


def main(dirs: list[str]) -> None:
    table = read_runs(*dirs)
    table = table[table["scene.name"] == "peaks"]
    failed = table[table["status"] != "completed"] if "status" in table else table[:0]
    table = table.drop_duplicates(["method", "particles.n"], keep="last")
    table = table[table["n_particles"].notna()].sort_values(["method", "particles.n"])
    report = Report(dirs[0], "Approximation of the peaks function (paper section 4.1)",
                    "Relative errors by Eq. 95 of the difference-form gradient (Eq. 19) on an "
                    "n x n lattice over [-3, 3]^2; build time covers the neighbour search and the "
                    "weights (after a warm-up, so no JIT compilation). One row per run.")
    report.table(shown(table, COLUMNS))
    if len(failed):
        report.text("Refused or failed runs:\n\n" + shown(failed, []).to_markdown(index=False))
    n = table["n_particles"].max()
    last = table[table["n_particles"] == n].set_index("method")

    figure, axes = subplots(1, 2, size=(5.5, 4.4))
    for ax, column, name in zip(axes[0], ("rel_error_dfdx", "rel_error_dfdy"),
                                ("df/dx (Fig. 10)", "df/dy (Fig. 11)"), strict=True):
        curves(ax, table, "n_particles", column)
        ax.set_title(name)
    sph = last[last.index.str.startswith("SPH")]["rel_error_dfdx"]
    other = last[~last.index.str.startswith("SPH")]["rel_error_dfdx"]
    best = last["rel_error_dfdx"].idxmin()
    if len(sph) and len(other):
        ratio = sph.max() / other.min()
        sentence = (f"At N = {n:.0f} the least accurate SPH kernel ({sph.idxmax()}) has "
                    f"{ratio:.0f}x the df/dx error of the most accurate RBF/MLS "
                    f"({other.idxmin()}), "
                    f"{agrees(ratio > 1, 'Fig. 10 (SPH kernels far less accurate)')}; the most "
                    f"accurate of all is {best}, "
                    f"{agrees(best == 'RBF-GE (gamma=0.01)', 'RBF-GE at gamma 0.01')}.")
    else:
        sentence = f"At N = {n:.0f} the most accurate method is {best}."
    report.figure(figure, "error_vs_n", sentence)

    ge = error_at(table, "RBF-GE (gamma=1)", n) / error_at(table, "RBF-GE (gamma=0.01)", n)
    imq = error_at(table, "RBF-IMQ (gamma=0.01)", n) / error_at(table, "RBF-IMQ (gamma=10)", n)
    rbf = table[table["method"].str.startswith("RBF")].copy()
    if len(rbf):
        rbf["family"] = rbf["method"].str.split(" ").str[0]
        rbf = rbf[rbf["n_particles"] == n]
        figure, axes = subplots(size=(5.5, 4.2))
        curves(axes[0, 0], rbf, "kernel.gamma", "rel_error_dfdx", by="family")
        axes[0, 0].set_title(f"shape parameter at N = {n:.0f}")
        ok = all(3 <= r <= 30 for r in (ge, imq) if np.isfinite(r))
        report.figure(figure, "error_vs_gamma",
                      f"At N = {n:.0f} the df/dx error of RBF-GE falls {ge:.3g}x from gamma 1 to "
                      f"0.01 and that of RBF-IMQ {imq:.3g}x from gamma 0.01 to 10, "
                      f"{agrees(ok, 'finding of about 10x each')}"
                      + ("" if np.isfinite(ge) and np.isfinite(imq)
                         else " (NaN: not in the sweep)") + ".")

    figure, axes = subplots(1, 2, size=(5.5, 4.4))
    curves(axes[0, 0], table, "n_particles", "build_seconds")
    axes[0, 0].set_title("build time (Fig. 9)")
    front = pareto_front(table["build_seconds"], table["rel_error_dfdx"])
    curves(axes[0, 1], table, "build_seconds", "rel_error_dfdx", front=front)
    axes[0, 1].set_title("df/dx error against build time")
    cheapest = last["build_seconds"].idxmin()
    dearest = last["build_seconds"].idxmax()
    on_front = sorted(set(table[front]["method"]))
    family_seconds = last["build_seconds"].groupby(last.index.str.split("-").str[0]).min()
    report.figure(figure, "build_time",
                  f"At N = {n:.0f} {cheapest} builds fastest ({last['build_seconds'].min():.3g} "
                  f"s) and {dearest} slowest ({last['build_seconds'].max():.3g} s); "
                  f"cheapest of each family: "
                  + ", ".join(f"{f} {t:.3g} s" for f, t in family_seconds.items()) + ", "
                  + agrees(cheapest.startswith("SPH"), "Fig. 9 (SPH cheapest)")
                  + f"; the dearest family is {family_seconds.idxmax()} ("
                  + ("as the paper's" if family_seconds.idxmax() == "MLS" else "the paper's:")
                  + " MLS)"
                  + f"; the Pareto front of build time against error is "
                  f"{', '.join(on_front)}.")
    report.write()


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
