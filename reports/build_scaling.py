"""Report of the build-scaling study: interpolant build time per center against the number
of centers (linear cost means a flat line).

    python reports/build_scaling.py multirun/build_scaling/<date>

Writes build_scaling.md and build_scaling.png into that directory.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from sphpf.io import save_figure, write_text  # noqa: E402
from sphpf.report import scalar_table  # noqa: E402


def main(sweep_dir: str) -> None:
    table = scalar_table(sweep_dir).sort_values("n_particles")
    table["us_per_center"] = table["build_seconds"] / table["n_particles"] * 1e6
    ratio = table["us_per_center"].max() / table["us_per_center"].min()
    shown = table[["kernel.family", "kernel.degree", "n_particles", "mean_neighbors",
                   "build_seconds", "us_per_center"]]
    text = ["# Interpolant build scaling", "",
            shown.to_markdown(index=False, floatfmt=".3f"), "",
            f"Per-center time varies by {ratio:.2f}x across the sweep "
            f"(1.0 = perfectly linear cost).", ""]
    out = Path(sweep_dir)
    write_text(out / "build_scaling.md", "\n".join(text))
    fig, ax = plt.subplots(figsize=(5.5, 4))
    ax.semilogx(table["n_particles"], table["us_per_center"], marker="o")
    ax.set_xlabel("number of centers")
    ax.set_ylabel("build time per center [us]")
    ax.set_ylim(0, table["us_per_center"].max() * 1.3)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    save_figure(fig, out / "build_scaling.png", dpi=130)
    print("\n".join(text))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
