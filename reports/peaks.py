"""Report of the peaks studies (paper section 4.1, Figs. 9-11): relative errors of df/dx and
df/dy, observed convergence orders and build times, per family (and shape parameter).

    python reports/peaks.py multirun/peaks/<date>  [multirun/peaks_gamma/<date> ...]

Writes peaks.md, peaks_errors.png and peaks_build_time.png into the first directory.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from sphpf.io import save_figure, write_text  # noqa: E402
from sphpf.report import method_label, observed_order, scalar_table  # noqa: E402


def label(row) -> str:
    return method_label(row["kernel.family"], row["kernel.gamma"])


def main(dirs: list[str]) -> None:
    table = pd.concat([scalar_table(d) for d in dirs], ignore_index=True)
    table = table[table["scene.name"] == "peaks"].copy()
    table["method"] = table.apply(label, axis=1)
    table = table.drop_duplicates(["method", "particles.n"], keep="last")
    table = table.sort_values(["method", "particles.n"])

    rows = []
    for method, group in table.groupby("method", sort=False):
        order_x = observed_order(group["spacing"], group["rel_error_dfdx"])
        order_y = observed_order(group["spacing"], group["rel_error_dfdy"])
        for _, run in group.iterrows():
            rows.append({
                "method": method, "n per side": int(run["particles.n"]),
                "particles": int(run["n_particles"]),
                "rel. error df/dx": f"{run['rel_error_dfdx']:.3e}",
                "rel. error df/dy": f"{run['rel_error_dfdy']:.3e}",
                "order x / y": f"{order_x:.2f} / {order_y:.2f}",
                "build s": f"{run['build_seconds']:.3f}",
                "max condition": f"{run['max_condition']:.1e}",
            })
    out = Path(dirs[0])
    text = ["# Peaks function: interpolant accuracy and cost (paper section 4.1)", "",
            "Relative errors by Eq. 95 of the difference-form gradient (Eq. 19) on an n x n",
            "lattice over [-3, 3]^2; the order is the slope of log(error) against",
            "log(spacing) over the sweep; build time covers neighbour search and weights.", "",
            pd.DataFrame(rows).to_markdown(index=False), ""]
    write_text(out / "peaks.md", "\n".join(text))

    methods = list(dict.fromkeys(table["method"]))
    colors = {m: plt.cm.tab20(i % 20) for i, m in enumerate(methods)}
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.4), sharey=True)
    for method, group in table.groupby("method", sort=False):
        style = "--" if method.startswith("SPH") else "-"
        marker = {"S": "s", "R": "o", "M": "^"}[method[0]]
        for ax, column in zip(axes, ("rel_error_dfdx", "rel_error_dfdy"), strict=True):
            ax.loglog(group["n_particles"], group[column], style, marker=marker,
                      color=colors[method], label=method)
    for ax, title in zip(axes, ("df/dx (Fig. 10)", "df/dy (Fig. 11)"), strict=True):
        ax.set_xlabel("number of particles")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("relative error (Eq. 95)")
    axes[1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    fig.tight_layout()
    save_figure(fig, out / "peaks_errors.png", dpi=130)

    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for method, group in table.groupby("method", sort=False):
        ax.loglog(group["n_particles"], group["build_seconds"], marker="o", label=method,
                  color=colors[method])
    ax.set_xlabel("number of particles")
    ax.set_ylabel("build time [s]")
    ax.set_title("Interpolant build time (Fig. 9)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    fig.tight_layout()
    save_figure(fig, out / "peaks_build_time.png", dpi=130)
    print("\n".join(text))
    print(f"wrote {out / 'peaks.md'}, peaks_errors.png, peaks_build_time.png")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
