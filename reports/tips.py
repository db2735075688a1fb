"""Report of dendrite sweeps (scene seed): tip distance and solid fraction at t = 0.1 and 0.2
against a converged reference, the theta0 = 0 / 45 degree difference of every method that
ran both, and speed against error.

    python reports/tips.py multirun/kernels/<date> [multirun/grid_anisotropy/<date> ...]
        [--reference 2.1062] [--out DIR]

The default reference is the project's converged FD tip distance at t = 0.2 (Richardson limit
of 9-point FD on 200-600 cells per side with the tanh seed, benchmarks/results/fd_study.md).
Writes tips.md, tips_distance.png and tips_speed_error.png into DIR (default: the first
directory).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import xarray as xr  # noqa: E402
import yaml  # noqa: E402

from sphpf.io import save_figure, write_text  # noqa: E402
from sphpf.report import method_label, result_files  # noqa: E402

REFERENCE_TIP = 2.1062  # FD Richardson limit at t = 0.2, theta0 = 0 (fd_study.md)
TIMES = (0.1, 0.2)


def method(config: dict) -> str:
    if config["solver"]["name"] == "fd":
        return f"FD {config['solver']['laplacian']}-point"
    return method_label(config["kernel"]["family"], config["kernel"]["gamma"])


def at(ds: xr.Dataset, name: str, t: float) -> float:
    """``name`` linearly interpolated in time to ``t`` (NaN outside the record)."""
    times = ds.t.values
    if not len(times) or t > times[-1] + 1e-9:
        return float("nan")
    return float(np.interp(t, times, ds[name].values))


def read(dirs: list[str]) -> tuple[pd.DataFrame, dict]:
    rows, curves = [], {}
    for path in [p for d in dirs for p in result_files(d)]:
        with xr.open_dataset(path) as ds:
            if ds.attrs.get("scene") != "seed":
                continue
            config = yaml.safe_load(ds.attrs["config"])
            row = {"method": method(config), "geometry": config["geometry"]["name"],
                   "particles": config["particles"]["distribution"]
                   if ds.attrs["solver"] == "sph_pfm" else "grid",
                   "theta0": float(config["model"]["theta0"]), "nodes": int(ds.sizes["node"]),
                   "status": ds.attrs["status"], "arms": int(ds.attrs["arm_count"]),
                   "steps": int(ds.attrs["steps"]), "wall_s": float(ds.attrs["wall_seconds"]),
                   "refitted": int(ds.attrs.get("refitted_rows", 0))}
            for t in TIMES:
                row[f"tip {t:g}"] = at(ds, "tip_distance", t)
                row[f"solid {t:g}"] = at(ds, "solid_fraction", t)
            rows.append(row)
            key = (row["method"], row["geometry"], row["particles"], row["theta0"])
            curves[key] = (ds.t.values.copy(), ds.tip_distance.values.copy())
    if not rows:
        raise SystemExit("no scene=seed results under " + ", ".join(dirs))
    return pd.DataFrame(rows), curves


def orientation_table(table: pd.DataFrame) -> pd.DataFrame:
    """(tip at 45 - tip at 0) / tip at 0 for every method run at both orientations."""
    rows = []
    for (name, geometry, particles), group in table.groupby(["method", "geometry", "particles"]):
        by_angle = group.set_index("theta0")
        if not {0.0, 45.0} <= set(by_angle.index):
            continue
        row = {"method": name, "geometry": geometry, "particles": particles}
        for t in TIMES:
            zero, rotated = by_angle.loc[0.0, f"tip {t:g}"], by_angle.loc[45.0, f"tip {t:g}"]
            row[f"45 vs 0 at t={t:g}"] = f"{100 * (rotated - zero) / zero:+.2f} %"
        rows.append(row)
    return pd.DataFrame(rows)


def main(dirs: list[str], reference: float, out: str | None = None) -> None:
    table, curves = read(dirs)
    table = table.sort_values(["geometry", "particles", "method", "theta0"])
    table["vs reference"] = 100 * (table["tip 0.2"] - reference) / reference
    shown = table.copy()
    for column in shown.columns:
        if column.startswith(("tip", "solid")):
            shown[column] = shown[column].map(lambda v: f"{v:.4f}")
    shown["vs reference"] = table["vs reference"].map(lambda v: f"{v:+.2f} %")
    shown["wall_s"] = table["wall_s"].map(lambda v: f"{v:.0f}")
    out = Path(out or dirs[0])
    out.mkdir(parents=True, exist_ok=True)
    text = ["# Dendrite tips (scene seed)", "",
            f"Tip distance = largest psi = 0.5 crossing from the seed centre along the growth "
            f"directions; `vs reference` is the tip at t = 0.2 against {reference:g} (the "
            "project's converged FD tip, benchmarks/results/fd_study.md). `refitted`: RBF rows "
            "refitted at a larger gamma (kernel.max_spread). Wall time covers build, spectrum "
            "and time loop on the machine that ran the sweep.", "",
            shown.to_markdown(index=False), ""]
    orientation = orientation_table(table)
    if len(orientation):
        text += ["## Orientation: theta0 = 45 against 0 degrees", "",
                 orientation.to_markdown(index=False), ""]
    write_text(out / "tips.md", "\n".join(text))

    fig, (ax, bars) = plt.subplots(1, 2, figsize=(14, 5.2), gridspec_kw={"width_ratios": [3, 2]})
    names = []
    for k, ((name, geometry, particles, theta0), (t, tip)) in enumerate(sorted(curves.items())):
        names.append(f"{name}, {geometry}/{particles}, {theta0:g} deg")
        ax.plot(t, tip, "--" if theta0 else "-", color=plt.cm.tab20(k % 20), label=names[-1])
    ax.axhline(reference, color="k", lw=0.8, ls=":", label=f"reference {reference:g} at t = 0.2")
    ax.set_xlabel("t")
    ax.set_ylabel("tip distance")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    ordered = table.sort_values("vs reference")
    labels = [f"{r['method']}, {r['geometry']}/{r['particles']}, {r['theta0']:g} deg"
              for _, r in ordered.iterrows()]
    bars.barh(labels, ordered["vs reference"],
              color=[plt.cm.tab20(names.index(label) % 20) if label in names else "grey"
                     for label in labels])
    bars.axvline(0.0, color="k", lw=0.8)
    bars.set_xlabel("tip at t = 0.2 vs reference [%]")
    bars.tick_params(axis="y", labelsize=7)
    bars.grid(True, axis="x", alpha=0.3)
    fig.tight_layout()
    save_figure(fig, out / "tips_distance.png", dpi=130)

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for _, run in table.iterrows():
        ax.loglog(run["wall_s"], abs(run["vs reference"]), "o")
        ax.annotate(f"{run['method']} {run['geometry']}/{run['particles']} {run['theta0']:g}",
                    (run["wall_s"], abs(run["vs reference"])), fontsize=6)
    ax.set_xlabel("wall seconds")
    ax.set_ylabel("|tip(0.2) - reference| / reference [%]")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    save_figure(fig, out / "tips_speed_error.png", dpi=130)
    print(out / "tips.md")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dirs", nargs="+", help="sweep or run directories")
    parser.add_argument("--reference", type=float, default=REFERENCE_TIP,
                        help="converged tip distance at t = 0.2")
    parser.add_argument("--out", help="directory for the report (default: the first dir)")
    arguments = parser.parse_args()
    main(arguments.dirs, arguments.reference, arguments.out)
