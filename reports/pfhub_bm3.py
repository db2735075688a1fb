"""Report of study ``pfhub_bm3``: PFHub benchmark 3a (dendritic growth, Karma-Rappel model,
[0, 960]^2, Delta = -0.3, D = 10, to t = 1500) run by sphpf, against the published PFHub
submissions: tip position, solid area and free energy against time, and each run's values at
t = 1000 and 1500 against the submissions' range and median; the convergence table (the
change of tip and solid area between runs that differ in one resolution key: the band's
spacing, the heat particles' spacing, the time step) and the tip against wall time.

    python reports/pfhub_bm3.py multirun/pfhub_bm3/<date> [more sweep dirs]

The submissions' series are read from ``reports/data/pfhub_bm3/`` (one CSV per quantity:
submission, t, value; README.md there names each submission's source). Writes report.md and
its figures into the first directory.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib import colormaps
from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

from sphpf.io import load
from sphpf.report import Report, at, read_runs, subplots

DATA = Path(__file__).resolve().parent / "data" / "pfhub_bm3"
TIMES = (1000.0, 1500.0)
PFHUB_LENGTH = 960.0  # the benchmark's domain side; the submissions' numbers are for it
DT_SAFETY = 0.9  # scene pfhub_bm3's scene.dt_safety: a run at another is a time-step study
CONVERGED_PERCENT = 2.0  # issue 13: the two finest resolutions agree to this in tip and area
NEAR = 0.05  # the cost figure draws the submissions within 5 % of our runs' median tip
# per stored quantity: our variable, its name in the table and sentences, its number format
QUANTITIES = {
    "tip_position": ("tip_phi05", "tip", "{:.1f}"),
    "solid_fraction": ("solid_area", "solid area", "{:,.0f}"),
    "free_energy": ("free_energy", "F", "{:,.0f}"),
}
AXIS_LABELS = {"tip_position": "tip position along y = 0 (phi = 0.5; W0)",
               "solid_fraction": "solid area, integral of (phi + 1) / 2 (W0^2)",
               "free_energy": "free energy F"}


def submissions(quantity: str) -> pd.DataFrame:
    """The stored series of ``quantity`` (submission, t, value), in the units we compare in:
    the submissions publish the solid area divided by the 960^2 domain, so it is multiplied
    back (our runs record the area itself, whatever their domain)."""
    table = pd.read_csv(DATA / f"{quantity}.csv")
    if quantity == "solid_fraction":
        table["value"] = table["value"] * PFHUB_LENGTH**2
    return table


def value_at(t: np.ndarray, values: np.ndarray, when: float) -> float:
    """``values(t)`` linearly interpolated to ``when``; NaN outside the series (a series
    that ends at 1500.81 has t = 1500, one that starts at 15.7 has no t = 10)."""
    if not len(t) or when < t[0] - 1e-9 or when > t[-1] + 1e-9:
        return float("nan")
    return float(np.interp(when, t, values))


def submissions_at(table: pd.DataFrame, when: float) -> pd.Series:
    """Each submission's value at ``when`` (those whose series covers it)."""
    values = {name: value_at(group["t"].to_numpy(), group["value"].to_numpy(), when)
              for name, group in table.groupby("submission", sort=True)}
    return pd.Series(values, dtype=float).dropna()


def resolution(row: pd.Series) -> dict | None:
    """A band run's resolution keys (what the convergence table refines): the band's and
    the heat particles' spacings and the time step's safety factor, with the model choices
    that must match for two runs to be compared (U on the band, the stencil, the box);
    None for a run without the band."""
    ds = load(row["result"])
    if ds.attrs.get("narrow_band") != "on":
        return None
    safety = row.get("scene.dt_safety")
    return {"band": float(ds.attrs["band_spacing"]), "heat": float(ds.attrs["particle_spacing"]),
            "dt x": float(safety) if pd.notna(safety) else DT_SAFETY,
            "U on band": ds.attrs.get("fine_heat", "off"),
            "stencil": ds.attrs.get("band_stencil", "plain"),
            "box": float(row["geometry.length"])}


def run_label(row: pd.Series, keys: dict | None) -> str:
    """``band 0.6 / heat 1.6`` for a band run of resolution ``keys`` (then ``, U on band``,
    ``, isotropic`` and ``, dt x0.45`` where the run used them), else the method and
    spacing."""
    if keys is not None:
        label = f"band {keys['band']:g} / heat {keys['heat']:g}"
        if keys["U on band"] == "on":
            label += ", U on band"
        if keys["stencil"] != "plain":
            label += f", {keys['stencil']}"
        if abs(keys["dt x"] - DT_SAFETY) > 1e-12:
            label += f", dt x{keys['dt x']:g}"
        return label
    spacing = row.get("particles.spacing")
    return f"{row['method']}, spacing {spacing:g}" if pd.notna(spacing) else row["method"]


def convergence(runs: pd.DataFrame, resolutions: dict, when: float) -> pd.DataFrame:
    """Each refinement the runs contain: two runs equal in every key of their
    ``resolutions`` (:func:`resolution`, by the runs' index) but one, that one refined from
    one value to the next the runs hold, and the relative change of the tip and the solid
    area at ``when`` (the finer against the coarser)."""
    keys = pd.DataFrame.from_dict({i: r for i, r in resolutions.items() if r is not None},
                                  orient="index")
    rows = []
    if keys.empty:
        return pd.DataFrame(rows)
    for refined in ("band", "heat", "dt x"):
        fixed = [key for key in keys if key != refined]
        for _, group in keys.groupby(fixed, sort=True):
            group = group.sort_values(refined, ascending=False)
            for coarse, fine in zip(group.index[:-1], group.index[1:], strict=True):
                change = {name: runs.at[fine, f"{name} {when:g}"] / runs.at[coarse,
                          f"{name} {when:g}"] - 1.0 for name in ("tip", "solid area")}
                rows.append({"refined": refined, "from": keys.at[coarse, refined],
                             "to": keys.at[fine, refined], "coarser run": runs.at[coarse, "run"],
                             f"tip {when:g} change %": 100 * change["tip"],
                             f"solid area {when:g} change %": 100 * change["solid area"]})
    return pd.DataFrame(rows)


def finest_pair(table: pd.DataFrame, when: float) -> str:
    """The criterion's sentence: the two finest band spacings' differences in tip and area
    (issue 13: at most 2 % for both), from the band refinement that ends finest."""
    bands = table[table["refined"] == "band"]
    if bands.empty:
        return "No two runs differ only in the band's spacing."
    finest = bands.sort_values("to").iloc[0]
    tip, area = (finest[f"{name} {when:g} change %"] for name in ("tip", "solid area"))
    verdict = "within" if max(abs(tip), abs(area)) <= CONVERGED_PERCENT else "outside"
    return (f"The two finest band spacings ({finest['from']:g} and {finest['to']:g} W0, "
            f"{finest['coarser run']} refined) differ by {tip:+.2f} % in tip and {area:+.2f} % "
            f"in solid area at t = {when:g}: {verdict} {CONVERGED_PERCENT:g} %.")


def where(value: float, others: pd.Series) -> str:
    """Where ``value`` sits among the submissions' values."""
    low, high, median = others.min(), others.max(), others.median()
    place = ("below every submission" if value < low else "above every submission"
             if value > high else "inside their range")
    return f"{place}, {100 * (value / median - 1):+.1f} % from the median"


def comparison(quantity: str, runs: pd.DataFrame, when: float) -> str:
    """``At t = 1500 our tip is X (run, inside their range, ...); the N submissions span A
    to B (median M).``"""
    variable, name, number = QUANTITIES[quantity]
    others = submissions_at(submissions(quantity), when)
    column = f"{name} {when:g}"
    ours = runs[runs[column].notna()]
    if others.empty:
        return f"No submission has a {name} at t = {when:g}."
    spread = (f"the {len(others)} submissions span {number.format(others.min())} to "
              f"{number.format(others.max())} (median {number.format(others.median())})")
    if ours.empty:
        return f"No run reached t = {when:g}; at that time {spread}."
    values = ", ".join(f"{number.format(v)} ({label}, {where(v, others)})"
                       for v, label in zip(ours[column], ours["run"], strict=True))
    return f"At t = {when:g} our {name} is {values}; {spread}."


def run_numbers(row: pd.Series, keys: dict | None, times) -> dict:
    """The table's numbers of one run (``keys``: its :func:`resolution`): each quantity at
    ``times``, the tip at phi = 0 at the last time (the other tip definition some
    submissions use), time reached, cost."""
    ds = load(row["result"])
    numbers = {"run": run_label(row, keys), "box": float(row["geometry.length"]),
               "t end": float(ds.t.values[-1]) if len(ds.t) else np.nan}
    for when in times:
        for variable, name, _ in QUANTITIES.values():
            numbers[f"{name} {when:g}"] = at(ds, variable, when)
    numbers[f"tip phi=0 {times[-1]:g}"] = at(ds, "tip_phi0", times[-1])
    numbers["steps"] = int(ds.attrs.get("steps", -1))
    numbers["peak GiB"] = round(float(ds.attrs.get("peak_memory_kb", np.nan)) / 2**20, 2)
    return numbers


def submission_table(times) -> pd.DataFrame:
    """One row per submission: its values at ``times``, then their min, median and max."""
    columns = {}
    for quantity, (_, name, _) in QUANTITIES.items():
        table = submissions(quantity)
        for when in times:
            columns[f"{name} {when:g}"] = submissions_at(table, when)
    rows = pd.DataFrame(columns)
    summary = pd.DataFrame({"min": rows.min(), "median": rows.median(), "max": rows.max()}).T
    return pd.concat([rows, summary]).rename_axis("submission").reset_index()


def spread_labels(ends: np.ndarray, gap: float) -> np.ndarray:
    """Heights for labels at ``ends``, at least ``gap`` apart (lines that end close together
    would print their names over one another), each moved up only as far as needed."""
    heights = np.asarray(ends, dtype=float).copy()
    order = np.argsort(heights)
    for below, above in zip(order[:-1], order[1:], strict=True):
        heights[above] = max(heights[above], heights[below] + gap)
    return heights


def figure(quantity: str, runs: pd.DataFrame):
    """Our runs (coloured) over the submissions (thin grey lines, named at their ends)."""
    variable, name, _ = QUANTITIES[quantity]
    figure, axes = subplots(size=(6.5, 4.5))
    ax = axes[0, 0]
    table = submissions(quantity)
    groups = list(table.groupby("submission"))
    for k, (_, group) in enumerate(groups):
        ax.plot(group["t"], group["value"], color="0.55", lw=0.8,
                label="PFHub 3a submissions" if k == 0 else None)
    ends = np.array([group["value"].iloc[-1] for _, group in groups])
    heights = spread_labels(ends, 0.035 * np.ptp(table["value"]))
    for (submission, group), height in zip(groups, heights, strict=True):
        ax.annotate(submission, (group["t"].iloc[-1], height), fontsize=6, color="0.4",
                    xytext=(2, 0), textcoords="offset points", va="center")
    palette = colormaps["tab20" if len(runs) > 10 else "tab10"]  # one colour per run
    for k, (_, row) in enumerate(runs.iterrows()):
        ds = load(row["result"])
        ax.plot(ds.t.values, ds[variable].values, color=palette(k % palette.N), lw=1.6,
                label=f"sphpf {row['run']}")
    ax.set_xlabel("t (tau0)")
    ax.set_ylabel(AXIS_LABELS[quantity])
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return figure


def cost_figure(runs: pd.DataFrame, resolutions: dict, when: float):
    """Speed against answer: each run's tip at ``when`` over its wall time (log scale), the
    submissions' tips within :data:`NEAR` of ours as grey lines (their wall times are not
    comparable: other machines)."""
    figure, axes = subplots(size=(6.5, 4.5))
    ax = axes[0, 0]
    column = f"tip {when:g}"
    ours = runs[column].median()
    for submission, tip in submissions_at(submissions("tip_position"), when).items():
        if abs(tip / ours - 1) > NEAR:  # far submissions would squash our runs together
            continue
        ax.axhline(tip, color="0.7", lw=0.8)
        ax.annotate(submission, (0.0, tip), xycoords=("axes fraction", "data"), fontsize=6,
                    color="0.4", xytext=(2, 2), textcoords="offset points")
    ax.plot(runs["wall_s"] / 60, runs[column], "o", color="C0")
    for k, (index, row) in enumerate(runs.iterrows()):
        keys = resolutions[index]
        label = row["run"] if keys is None else (
            f"{keys['band']:g} / {keys['heat']:g}"
            + (f", dt x{keys['dt x']:g}" if abs(keys["dt x"] - DT_SAFETY) > 1e-12 else "")
            + (f", {keys['stencil']}" if keys["stencil"] != "isotropic" else ""))
        ax.annotate(label, (row["wall_s"] / 60, row[column]), fontsize=6,
                    xytext=(4, 3 - 8 * (k % 3)), textcoords="offset points")
    ax.set_xscale("log")
    ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))  # 1, 2, 5, 10, 20 min
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("wall time of the run (min; labels: band / heat particle spacing, W0; "
                  "isotropic stencil unless named)")
    ax.set_ylabel(f"tip at t = {when:g} (phi = 0.5; W0)")
    ax.grid(True, alpha=0.3, which="both")
    return figure


def main(dirs: list[str], times=TIMES) -> None:
    table = read_runs(*dirs)
    if "scene.name" in table:  # sweeps of other scenes in the same directory are skipped
        table = table[table["scene.name"] == "pfhub_bm3"]
    done = table[table["status"] == "completed"].copy()
    if done.empty:
        sys.exit(f"no completed pfhub_bm3 run under {', '.join(dirs)}")
    resolutions = {index: resolution(row) for index, row in done.iterrows()}
    extra = pd.DataFrame([run_numbers(row, resolutions[index], times)
                          for index, row in done.iterrows()], index=done.index)
    done = done.drop(columns=[c for c in extra if c in done]).join(extra)
    # the table's order: coarse to fine (band, then heat particles, then time step)
    done["order"] = [tuple(-keys[key] for key in ("band", "heat", "dt x")) if keys else ()
                     for keys in resolutions.values()]
    done = done.sort_values(["order", "run"]).drop(columns="order")
    done["wall_s"] = done["wall_s"].round(1)
    count = submissions("tip_position")["submission"].nunique()
    intro = ("PFHub benchmark 3a (usnistgov/pfhub benchmarks/benchmark3.ipynb) against "
             f"{count} published submissions (reports/data/pfhub_bm3/README.md names their "
             "sources). Tip: the last phi = 0.5 crossing along y = 0 (the benchmark's text; "
             "submissions differ in the level they used, phi = 0 lies about 0.8 W0 further "
             "out, the `tip phi=0` column); solid area: the integral of (phi + 1) / 2, which "
             "PFHub calls the solid fraction (the submissions' values divided by 960^2, "
             "multiplied back here). `run`: band node / heat particle spacing in W0; `box`: "
             "the domain side. One row per run, then the submissions at the same times.")
    small = done[done["box"] < PFHUB_LENGTH - 1e-6]
    if not small.empty:
        intro += (f" Runs on a box smaller than {PFHUB_LENGTH:g} ("
                  + ", ".join(f"{b:g}" for b in sorted(small["box"].unique()))
                  + ") are not the benchmark: their free energy and late values do not "
                    "compare.")
    report = Report(dirs[0], "PFHub benchmark 3a against the published submissions", intro)
    shown = [c for c in ["run", "box", "t end", *extra.columns.drop(["run", "box", "t end"]),
                         "wall_s"] if c in done]
    report.table(done[shown], floatfmt=".7g")
    steps = convergence(done, resolutions, times[-1])
    if not steps.empty:
        report.text("Convergence: each pair of runs that differ in one resolution key only "
                    "(the band's spacing, the heat particles' spacing, or the time step as a "
                    "fraction of its explicit bound), the finer against the coarser. "
                    + finest_pair(steps, times[-1]))
        report.table(steps, floatfmt=".4g")
    refused = table[table["status"] != "completed"]
    if not refused.empty:
        report.text("Not completed: " + "; ".join(f"{r['run']}: {r['status']}"
                                                 for _, r in refused.iterrows()))
    report.text("The submissions (linear interpolation in their series; nan where a series "
                "does not cover the time):")
    report.table(submission_table(times), floatfmt=".7g")
    for quantity in QUANTITIES:
        sentence = " ".join(comparison(quantity, done, when) for when in times)
        report.figure(figure(quantity, done), quantity, sentence)
    fastest = done.loc[done["wall_s"].idxmin()]
    cores = load(fastest["result"]).attrs.get("cores", "?")
    report.figure(cost_figure(done, resolutions, times[-1]), "cost",
                  f"Tip at t = {times[-1]:g} against the run's wall time on the machine that "
                  f"ran it ({cores} cores); the fastest run, {fastest['run']}, took "
                  f"{fastest['wall_s'] / 60:.1f} min.")
    report.write()


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
