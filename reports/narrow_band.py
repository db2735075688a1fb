"""Report of the narrow-band study (experiments/narrow_band.yaml: the lattice band;
experiments/narrow_band_gauss.yaml: the Gauss band, paper section 3): accuracy of band runs
against full-domain runs at the band's spacing and the converged FD tip, the theta0 = 0 / 45
degree difference, the band's own records, the lattice and Gauss bands side by side
(accuracy, orientation, speed), and the paper's Fig. 24 (band particles coloured by psi at
several times, mode 6) from each band.

    python reports/narrow_band.py SWEEP_DIR [SWEEP_DIR ...] [--full DIR ...]
        [--reference 2.1062] [--out DIR]

Each SWEEP_DIR holds band runs (narrow_band=on; the lattice band or narrow_band=gauss);
full runs (narrow_band=off, scene seed) are read from them and every --full directory. A
band run is compared with the full run of the same kernel family, mode and theta0 whose
particle spacing is the band's spacing. Writes narrow_band.md, narrow_band_fig24.png (the
lattice band) and narrow_band_fig24_gauss.png (the Gauss band) into DIR (default: the first
SWEEP_DIR).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import yaml  # noqa: E402

from sphpf.io import load  # noqa: E402
from sphpf.report import method_label, result_files  # noqa: E402

REFERENCE_TIP = 2.1062  # FD Richardson limit at t = 0.2, mode 4, theta0 = 0 (fd_study.md)
TIMES = (0.1, 0.2)
# what a band run and its full run share (the full run's family: the band run's kernel, or
# RBF-GE's for the comparison with the full-domain run of the default job's kernel)
KEYS = ["particles", "mode", "theta0", "seed width"]


def at(ds, name: str, t: float) -> float:
    """``name`` linearly interpolated in time to ``t`` (NaN past the last record)."""
    times = ds.t.values
    if not len(times) or t > times[-1] + 1e-9:
        return math.nan
    return float(np.interp(t, times, ds[name].values))


def row_of(path: Path, ds, times=TIMES) -> dict:
    config = yaml.safe_load(ds.attrs["config"])
    band = ds.attrs.get("narrow_band") == "on"
    row = {"path": str(path), "band": band, "family": config["kernel"]["family"],
           "method": method_label(config["kernel"]["family"], config["kernel"]["gamma"]),
           "mode": int(config["model"]["mode"]), "theta0": float(config["model"]["theta0"]),
           "particles": config["particles"]["distribution"],
           "domain": float(config["particles"]["spacing"] or 0.02),
           "band spacing": float(ds.attrs["band_spacing"]) if band else math.nan,
           "seed width": float(config["scene"].get("width", 0.0)),
           "refinement": ds.attrs.get("band_refinement", "lattice") if band else "",
           "band stencil": stencil_label(ds.attrs, config) if band else "",
           "band snapshots": int(ds.sizes.get("band_snapshot", 0)),
           "status": ds.attrs["status"], "steps": int(ds.attrs["steps"]),
           "wall_s": float(ds.attrs["wall_seconds"])}
    for t in times:
        row[f"tip {t:g}"] = at(ds, "tip_distance", t)
        row[f"solid {t:g}"] = at(ds, "solid_fraction", t)
    if band:
        released = ds.latent_released.values
        latent_heat = float(config["model"]["latent_heat"])
        gained = latent_heat * (ds.band_solid.values - ds.band_solid.values[0])
        row.update({
            "band nodes (max)": int(ds.band_particles.max()),
            "rebuilds / step": float(ds.band_rebuilds.values[-1] / max(row["steps"], 1)),
            "margin (min)": float(np.nanmin(ds.band_margin.values)),
            "psi range": f"[{float(ds.psi_min.min()):.2g}, {float(ds.psi_max.max()):.4g}]",
            "latent balance": float(np.abs(released - gained).max() / max(released[-1], 1e-300)),
            "loop_s": float(ds.attrs.get("loop_seconds", math.nan))})
    return row


def stencil_label(attrs, config) -> str:
    """The band's stencil and where U lives: ``mls_s4 isotropic, U on band`` on the
    lattice, ``rbf_ge rows (Gauss degree 2), U coarse`` on the Gauss points."""
    family = attrs.get("band_kernel", config["kernel"]["family"])
    heat = "on band" if attrs.get("fine_heat") == "on" else "coarse"
    if attrs.get("band_refinement") == "gauss":
        return f"{family} rows (Gauss degree {int(attrs['gauss_degree'])}), U {heat}"
    return f"{family} {attrs['band_stencil']}, U {heat}"


def read(sweeps: list[str], full_dirs: list[str], times=TIMES) -> tuple[pd.DataFrame, list[Path]]:
    """All seed results: one row each, and the paths of the band runs."""
    rows, seen = [], set()
    for directory in [*sweeps, *full_dirs]:
        for path in result_files(directory):
            if path.resolve() in seen:
                continue
            seen.add(path.resolve())
            ds = load(path)
            if ds.attrs.get("scene") == "seed":
                rows.append(row_of(path, ds, times))
    if not rows:
        raise SystemExit(f"no scene=seed results under {', '.join(sweeps)}")
    table = pd.DataFrame(rows)
    return table, [Path(p) for p in table.loc[table["band"], "path"]]


def compare(table: pd.DataFrame, reference: float, times=TIMES) -> pd.DataFrame:
    """Each band run with its differences to the matching full run (the one that ran
    longest) and the FD tip at t = 0.2."""
    bands, fulls = table[table["band"]].copy(), table[~table["band"]]
    for label in ("full", "full RBF-GE"):
        for t in times:
            for what in ("tip", "solid"):
                bands[f"{what} {t:g} vs {label}"] = math.nan
    for index, run in bands.iterrows():
        for label, family in (("full", run["family"]), ("full RBF-GE", "rbf_ge")):
            match = fulls[(fulls[KEYS] == run[KEYS]).all(axis=1) &
                          (fulls["family"] == family) &
                          np.isclose(fulls["domain"], run["band spacing"])]
            if not len(match):
                continue
            full = match.sort_values("steps").iloc[-1]
            for t in times:
                for what in ("tip", "solid"):
                    column = f"{what} {t:g}"
                    bands.loc[index, f"{column} vs {label}"] = \
                        100 * (run[column] / full[column] - 1)
    fd_case = (bands["mode"] == 4) & (bands["theta0"] == 0)
    last = f"tip {times[-1]:g}"  # the reference is the converged tip at the last time
    bands[f"{last} vs FD"] = np.where(fd_case, 100 * (bands[last] / reference - 1), math.nan)
    return bands.sort_values(["refinement", "mode", "family", "domain", "theta0"])


def orientation(bands: pd.DataFrame, times=TIMES) -> pd.DataFrame:
    """(tip at 45 - tip at 0) / tip at 0 for every band setup run at both orientations."""
    rows = []
    setup = ["method", "band stencil", "mode", "domain", "band spacing", "seed width"]
    for keys, group in bands.groupby(setup):
        by_angle = group.drop_duplicates("theta0", keep="last").set_index("theta0")
        if not {0.0, 45.0} <= set(by_angle.index):
            continue
        row = dict(zip(setup, keys, strict=True))
        for t in times:
            zero, rotated = by_angle.loc[0.0, f"tip {t:g}"], by_angle.loc[45.0, f"tip {t:g}"]
            row[f"45 vs 0 at t={t:g}"] = f"{100 * (rotated - zero) / zero:+.2f} %"
        rows.append(row)
    return pd.DataFrame(rows)


def criteria(bands: pd.DataFrame, turned: pd.DataFrame, times=TIMES) -> pd.DataFrame:
    """Issue 9's accuracy criteria per band setup (mode 4): the largest |difference| of tip
    and solid fraction at ``times`` from the full RBF-GE run (theta0 = 0, the default
    sharp seed), from the same kernel's full run, and the 45 vs 0 tip difference at
    the last time with each seed."""
    rows = []
    setup = ["method", "band stencil", "domain", "band spacing"]
    mode4 = bands[bands["mode"] == 4]
    for keys, group in mode4.groupby(setup):
        row = dict(zip(setup, keys, strict=True))
        plain = group[(group["theta0"] == 0) & (group["seed width"] == 0)]
        for label in ("full RBF-GE", "full"):
            columns = [f"{what} {t:g} vs {label}" for t in times for what in ("tip", "solid")]
            worst = plain[columns].abs().max(axis=1).max() if len(plain) else math.nan
            row[f"largest vs {label}"] = percent(worst).lstrip("+")
        for name, tanh in (("sharp", False), ("tanh", True)):
            match = turned[(turned["mode"] == 4) & (turned["method"] == row["method"]) &
                           (turned["band stencil"] == row["band stencil"]) &
                           np.isclose(turned["domain"], row["domain"]) &
                           ((turned["seed width"] > 0) == tanh)] if len(turned) else turned
            row[f"45 vs 0 ({name} seed)"] = match[f"45 vs 0 at t={times[-1]:g}"].iloc[0] \
                if len(match) else ""
        rows.append(row)
    return pd.DataFrame(rows)


def side_by_side(bands: pd.DataFrame, times=TIMES) -> pd.DataFrame:
    """Mode 4, one row per band setup (refinement, domain particles, band stencil, seed):
    the tip at the last time at theta0 = 0 against the converged FD tip, the 45 vs 0
    difference, and the theta0 = 0 run's steps, wall and loop seconds and largest band."""
    last = f"tip {times[-1]:g}"
    setup = ["refinement", "method", "band stencil", "domain", "band spacing", "seed width"]
    rows = []
    for keys, group in bands[bands["mode"] == 4].groupby(setup):
        by_angle = group.drop_duplicates("theta0", keep="last").set_index("theta0")
        row = dict(zip(setup, keys, strict=True))
        row["band spacing"] = f"{row['band spacing']:.4g}"
        row["seed"] = "tanh" if row.pop("seed width") > 0 else "sharp"
        row["domain particles"] = row.pop("method")
        zero = by_angle.loc[0.0] if 0.0 in by_angle.index else None
        rotated = by_angle.loc[45.0] if 45.0 in by_angle.index else None
        row[f"{last} (theta0 0)"] = f"{zero[last]:.4f}" if zero is not None else ""
        row["vs FD"] = percent(zero[f"{last} vs FD"]) if zero is not None else ""
        row["45 vs 0"] = percent(100 * (rotated[last] / zero[last] - 1)) \
            if zero is not None and rotated is not None else ""
        for column, shown in (("steps", "steps"), ("wall_s", "wall s"), ("loop_s", "loop s"),
                              ("band nodes (max)", "band points (max)")):
            row[shown] = f"{zero[column]:.0f}" if zero is not None else ""
        rows.append(row)
    order = ["refinement", "domain particles", "band stencil", "domain", "band spacing", "seed"]
    table = pd.DataFrame(rows)
    return table[order + [c for c in table.columns if c not in order]] if len(table) else table


def loop_ratios(bands: pd.DataFrame) -> list[str]:
    """Each Gauss band setup's theta0 = 0 loop seconds over the lattice band's of the same
    domain particles (method and spacing), seed and mode 4: one sentence each."""
    zero = bands[(bands["mode"] == 4) & (bands["theta0"] == 0)]
    lattice = zero[zero["refinement"] == "lattice"]
    gauss = zero[zero["refinement"] == "gauss"].sort_values(["band stencil", "seed width"])
    sentences = []
    for _, run in gauss.iterrows():
        match = lattice[(lattice["method"] == run["method"]) &
                        np.isclose(lattice["domain"], run["domain"]) &
                        np.isclose(lattice["seed width"], run["seed width"])]
        if not len(match):
            continue
        base = match.iloc[-1]
        seed = "tanh" if run["seed width"] > 0 else "sharp"
        sentences.append(
            f"- {run['band stencil']} ({seed} seed, {run['method']} domain particles at "
            f"{run['domain']:g}): loop {run['loop_s']:.1f} s against the lattice band's "
            f"{base['loop_s']:.1f} s ({run['loop_s'] / base['loop_s']:.2f}x), whole run "
            f"{run['wall_s']:.1f} s against {base['wall_s']:.1f} s "
            f"({run['wall_s'] / base['wall_s']:.2f}x), {run['band nodes (max)']:.0f} band "
            f"points against {base['band nodes (max)']:.0f}.")
    return sentences


def rebuild_cost(paths: list[Path]) -> tuple[pd.DataFrame, str]:
    """Every rebuild of the band runs (nodes added, band size, seconds), binned by nodes
    added, and a least-squares fit ``seconds = a + b added + c size`` over all of them: a
    rebuild costs what changed when b's part of a median rebuild outweighs c's."""
    frames = []
    for path in paths:
        ds = load(path)
        if "rebuild_step" in ds and ds.sizes["rebuild"]:
            frames.append(pd.DataFrame({"added": ds.rebuild_added.values,
                                        "size": ds.rebuild_size.values,
                                        "seconds": ds.rebuild_seconds.values}))
    if not frames:
        return pd.DataFrame(), ""
    rebuilds = pd.concat(frames, ignore_index=True)
    edges = np.unique(np.quantile(rebuilds["added"], np.linspace(0, 1, 6)))
    bins = pd.cut(rebuilds["added"], edges, include_lowest=True)
    table = rebuilds.groupby(bins, observed=True).agg(
        rebuilds=("seconds", "size"), added=("added", "median"), size=("size", "median"),
        ms=("seconds", lambda v: 1e3 * np.median(v))).reset_index(drop=True)
    table.columns = ["rebuilds", "nodes added (median)", "band size (median)",
                     "rebuild ms (median)"]
    design = np.column_stack([np.ones(len(rebuilds)), rebuilds["added"], rebuilds["size"]])
    (a, b, c), *_ = np.linalg.lstsq(design, rebuilds["seconds"].to_numpy(), rcond=None)
    added, size = rebuilds["added"].median(), rebuilds["size"].median()
    fit = (f"Least squares over all {len(rebuilds)} rebuilds: seconds = {a * 1e3:.2f} ms + "
           f"{b * 1e6:.2f} us x nodes added + {c * 1e6:.3f} us x band size; at the median "
           f"rebuild ({added:.0f} added, {size:.0f} in the band) the added nodes' part is "
           f"{b * added * 1e3:.2f} ms and the band size's {c * size * 1e3:.2f} ms.")
    return table, fit


def percent(value: float) -> str:
    return "" if not np.isfinite(value) else f"{value:+.2f} %"


#: Fig. 24's file per band refinement
FIGURE24 = {"lattice": "narrow_band_fig24.png", "gauss": "narrow_band_fig24_gauss.png"}


def figure24(bands: pd.DataFrame, out: Path, refinement: str = "lattice") -> Path | None:
    """Fig. 24: the band nodes of one mode-6 run of ``refinement`` (else any of its band
    runs with snapshots: RBF-GE domain particles, the finest, theta0 = 0, the sharp seed
    first) coloured by psi at each band snapshot."""
    own = bands[(bands["refinement"] == refinement) & (bands["band snapshots"] > 0)]
    if not len(own):
        return None
    order = own.assign(six=own["mode"] != 6, other=own["family"] != "rbf_ge")
    chosen = order.sort_values(["six", "other", "domain", "theta0", "seed width",
                                "band stencil"]).iloc[0]
    ds = load(chosen["path"])
    count = ds.sizes["band_snapshot"]
    cols = min(count, 3)
    rows = math.ceil(count / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 4.0 * rows), squeeze=False)
    extent = (float(ds.x.min()), float(ds.x.max()), float(ds.y.min()), float(ds.y.max()))
    for k, axis in enumerate(axes.ravel()):
        if k >= count:
            axis.axis("off")
            continue
        start, n = int(ds.band_start[k]), int(ds.band_count[k])
        part = slice(start, start + n)
        image = axis.scatter(ds.band_x.values[part], ds.band_y.values[part],
                             c=ds.band_psi.values[part], s=0.3, cmap="coolwarm", vmin=0.0,
                             vmax=1.0, linewidths=0)
        axis.set_xlim(extent[0], extent[1])
        axis.set_ylim(extent[2], extent[3])
        axis.set_aspect("equal")
        axis.set_title(f"t = {float(ds.band_t[k]):.3g}: {n} band "
                       f"{'points' if refinement == 'gauss' else 'nodes'}", fontsize=9)
    band = (f"Gauss band: {chosen['band stencil'].split(',')[0]}, mean spacing "
            f"{chosen['band spacing']:.3g}" if refinement == "gauss" else
            f"lattice band {chosen['band spacing']:g}")
    fig.suptitle(f"{band}, mode {chosen['mode']}, {chosen['method']} domain particles "
                 f"{chosen['domain']:g} (paper Fig. 24)", fontsize=10)
    fig.colorbar(image, ax=axes.ravel().tolist(), label="psi", shrink=0.8)
    path = out / FIGURE24[refinement]
    fig.savefig(path, dpi=130)
    return path


def main(sweeps: str | list[str], full_dirs: list[str], reference: float,
         out: str | None = None, times=TIMES) -> Path:
    sweeps = [sweeps] if isinstance(sweeps, str) else list(sweeps)
    table, _ = read(sweeps, full_dirs, times)
    bands = compare(table, reference, times)
    out = Path(out or sweeps[0])
    out.mkdir(parents=True, exist_ok=True)
    shown = bands.drop(columns=["path", "band", "family", "band snapshots"])
    for column in shown.columns:
        if column.endswith(("vs full", "vs full RBF-GE", "vs FD")):
            shown[column] = bands[column].map(percent)
        elif column.startswith(("tip", "solid")):
            shown[column] = bands[column].map(lambda v: f"{v:.4f}")
    for column in ("wall_s", "loop_s"):
        shown[column] = bands[column].map(lambda v: f"{v:.0f}")
    shown["rebuilds / step"] = bands["rebuilds / step"].map(lambda v: f"{v:.3f}")
    shown["latent balance"] = bands["latent balance"].map(lambda v: f"{v:.1e}")
    fulls = table[~table["band"]].drop(columns=["path", "band", "family", "band spacing",
                                                "refinement", "band snapshots"])
    fulls = fulls.dropna(axis=1, how="all")
    last = times[-1]
    text = ["# Narrow band (experiments/narrow_band.yaml, experiments/narrow_band_gauss.yaml)",
            "",
            "Band runs (narrow_band=on: psi on the `lattice` band's nodes of `band spacing`, "
            "or on the `gauss` band's points, the Gauss points of the domain particles' mesh "
            "triangles of mean spacing `band spacing`; T on the domain particles at "
            "`domain`) against full runs at the band's spacing (`vs full`) and the converged "
            f"FD tip {reference:g} at t = {last:g} (`vs FD`, mode 4, theta0 = 0). `latent "
            "balance`: max |latent_released - K x band solid gained| / released (round-off "
            "when conservative). `margin`: smallest distance of the 0.5 isocontour to the "
            "band's edge. Times from the machine that ran the sweep.", "",
            shown.to_markdown(index=False), ""]
    paired = side_by_side(bands, times)
    if len(paired):
        text += ["## Lattice and Gauss bands side by side (mode 4)", "",
                 f"`tip {last:g} (theta0 0)` and `vs FD`: the tip at t = {last:g} with theta0 "
                 f"= 0 against the converged FD tip {reference:g}; `45 vs 0`: (tip at theta0 "
                 "= 45 - tip at 0) / tip at 0; `steps`, `wall s` (the whole run: build, "
                 "compile, loop), `loop s` (the time loop) and `band points (max)` (the most "
                 "active band nodes or Gauss points) of the theta0 = 0 run. The seconds are "
                 "each sweep's own, under the load it ran at: the two bands' speeds compare "
                 "where they were timed side by side, in the same minutes.", "",
                 paired.to_markdown(index=False), ""]
        ratios = loop_ratios(bands)
        if ratios:
            text += ["The Gauss band against the lattice band of the same domain particles "
                     "and seed (theta0 = 0):", "", *ratios, ""]
    turned = orientation(bands, times)
    summary = criteria(bands, turned, times)
    if len(summary):
        text += ["## Accuracy criteria (mode 4)", "",
                 "`largest vs full RBF-GE`: the largest |difference| of tip and solid "
                 f"fraction at t = {', '.join(f'{t:g}' for t in times)} from the full run at "
                 "the band's spacing with RBF-GE particles (`narrow_band=off`, the default "
                 "kernel), theta0 = 0 and the default sharp seed; `largest vs full`: the same "
                 "against the full run of the band run's own kernel; `45 vs 0`: the tip "
                 f"difference at t = {last:g} between theta0 = 45 and 0 degrees.", "",
                 summary.to_markdown(index=False), ""]
    if len(turned):
        text += ["## Orientation: theta0 = 45 against 0 degrees (band runs)", "",
                 turned.to_markdown(index=False), ""]
    for refinement, name in (("lattice", "lattice band"), ("gauss", "Gauss band")):
        own = bands[bands["refinement"] == refinement]
        rebuilds, fit = rebuild_cost([Path(p) for p in own["path"]])
        if len(rebuilds):
            text += [f"## Rebuild cost against nodes added ({name})", "",
                     rebuilds.to_markdown(index=False), "", fit, ""]
    if len(fulls):
        text += ["## Full runs read", "", fulls.to_markdown(index=False), ""]
    for refinement, name in (("lattice", "lattice band nodes"), ("gauss", "Gauss points")):
        picture = figure24(bands, out, refinement)
        if picture is not None:
            text += [f"## Fig. 24 ({name})", "",
                     f"![{name} coloured by psi]({picture.name})", ""]
    path = out / "narrow_band.md"
    path.write_text("\n".join(text))
    print(path)
    return path


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweeps", nargs="+",
                        help="the narrow-band sweep directories (lattice and Gauss bands)")
    parser.add_argument("--full", nargs="*", default=[], help="directories of full runs")
    parser.add_argument("--reference", type=float, default=REFERENCE_TIP,
                        help="converged tip distance at t = 0.2 (mode 4, theta0 = 0)")
    parser.add_argument("--out", help="directory for the report (default: the first sweep)")
    arguments = parser.parse_args()
    main(arguments.sweeps, arguments.full, arguments.reference, arguments.out)
