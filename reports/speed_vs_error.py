"""Report of study ``speed_vs_error``: wall time (build, spectrum, time loop) against the
error of tip(0.2) relative to the converged reference, every method a curve over its
resolutions, the Pareto front marked. Where the sweep ran several integrators
(``solver.integrator``), each (method, integrator) is a curve and every method's best
integrator is named: the one that reaches the method's finest Euler error cheapest.
Narrow-band runs (study ``speed_vs_error_bands``) are curves of their own over the band's
spacing, named by stencil, band and domain ratio (:func:`band_label`), on the same front; for
|error| 1 %, 0.5 % and 0.25 % the report names the cheapest run of all and FD 9-point's
factor against it (:func:`cheapest_at_levels`).

    python reports/speed_vs_error.py multirun/speed_vs_error/<date> [more sweep dirs]
        [--reference 2.1062] [--target MLS-S4] [--time 0.2]

Writes report.md and its figures into the first directory.
"""

from __future__ import annotations

import argparse

import numpy as np
import xarray as xr

from sphpf.report import (
    DENDRITE_COLUMNS,
    REFERENCE_TIP,
    Report,
    curves,
    family_label,
    latest,
    pareto_front,
    percent,
    read_runs,
    shown,
    subplots,
)

# cost of an explicit 2D run against spacing h: nodes ~ h^-2 and steps ~ h^-2 (dt ~ h^2)
COST_ORDER = 4.0


def cost_at(group, error: float, cost: str = "wall_s") -> tuple[float, float, str]:
    """(spacing, wall seconds) at which a method reaches |error|: the cheapest run that does;
    else |error| ~ h^order fitted over its three finest runs and extrapolated to the spacing
    that reaches it, the wall time scaled from its finest run as h^-COST_ORDER (a fit of the
    wall times themselves follows the fixed start-up cost of the coarse runs)."""
    reached = group[group["error"].abs() <= error]
    if len(reached):
        best = reached.loc[reached[cost].idxmin()]
        return best["resolution"], best[cost], "measured"
    finest = group.sort_values("resolution").head(3)
    if len(finest) < 2 or np.ptp(finest["resolution"]) == 0:
        return np.nan, np.nan, "too few runs"
    order = np.polyfit(np.log(finest["resolution"].to_numpy(float)),
                       np.log(finest["error"].abs().to_numpy(float)), 1)[0]
    if order <= 0:
        return np.nan, np.nan, "not converging"
    run = finest.iloc[0]
    spacing = run["resolution"] * (error / abs(run["error"])) ** (1.0 / order)
    wall = run[cost] * (run["resolution"] / spacing) ** COST_ORDER
    return float(spacing), float(wall), f"extrapolated: order {order:.2f} in h, cost ~ h^-4"


#: a narrow band's name in the method's label, by its result's ``band_refinement``
BAND_NAMES = {"lattice": "band", "gauss": "Gauss band"}


def with_resolution(table):
    """``resolution``: the spacing psi is solved at, the band's (its result's
    ``band_spacing``; a Gauss band's mean) on a narrow band, else the particles' or the FD
    cells'; ``band``: whether the run had one; ``band name``: which (:data:`BAND_NAMES`);
    ``domain ratio``: the domain particles' spacing over the band's; ``config_hash`` and
    ``compile_s`` (Numba's compile seconds inside the wall time) from the result."""
    table = table.copy()
    spacings, names, hashes, compiles = [], [], [], []
    for path, spacing in zip(table["result"], table["particles.spacing"], strict=True):
        with xr.open_dataset(path) as ds:
            band = ds.attrs.get("narrow_band", "off") == "on"
            names.append(BAND_NAMES[ds.attrs.get("band_refinement", "lattice")] if band else "")
            spacings.append(float(ds.attrs["band_spacing"]) if band else float(spacing))
            hashes.append(str(ds.attrs.get("config_hash", path)))
            compiles.append(float(ds.attrs.get("compile_seconds", np.nan)))
    table["resolution"], table["band name"] = spacings, names
    table["band"] = table["band name"] != ""
    table["domain ratio"] = table["particles.spacing"].astype(float) / table["resolution"]
    table["config_hash"], table["compile_s"] = hashes, compiles
    return table


def fastest_of_repeats(table, cost: str = "wall_s"):
    """One row per configuration (its result's ``config_hash``): a configuration run more
    than once keeps its fastest run. Why: the first run of a fresh checkout also compiles
    Numba's kernels (``compile_s``), and a run on a shared machine is slowed by the others."""
    if "config_hash" not in table:
        return table
    return table.loc[table.groupby("config_hash", sort=False)[cost].idxmin()]


def band_label(run) -> str:
    """A band run's name after its method's: the stencil (``narrow_band.stencil``: plain or
    isotropic) of a lattice band, the band's name (:data:`BAND_NAMES`), its family where it
    is not the method's (``narrow_band.kernel``), and the domain particles' spacing as a
    multiple of a lattice band's (``domain ratio``: 2x, 3x)."""
    lattice = run.get("band name", "band") == "band"
    words = [run.get("band name", "band")]
    stencil = run.get("narrow_band.stencil")
    if lattice and isinstance(stencil, str):
        words.insert(0, stencil)
    family, own = run.get("narrow_band.kernel"), run.get("kernel.family")
    if isinstance(family, str) and family != own:
        words.insert(-1, family_label(family))
    label = " ".join(words)
    ratio = run.get("domain ratio")
    if lattice and isinstance(ratio, float) and np.isfinite(ratio):
        label += f", domain {ratio:.2g}x"
    return label


def label_runs(table):
    """``method`` with its band's name (:func:`band_label`) appended for narrow-band runs and
    its integrator where the runs have several (Euler's runs keep the bare name); ``base
    method``: the name with the band, without the integrator; ``domain method``: the name of
    the method alone (the full-domain runs' name)."""
    table = table.copy()
    table["domain method"] = table["method"]
    if "band" in table and table["band"].any():
        bands = table["band"]
        table.loc[bands, "method"] = [f"{run['method']}, {band_label(run)}"
                                      for _, run in table[bands].iterrows()]
    table["base method"] = table["method"]
    column = "solver.integrator"
    if column in table and table[column].nunique() > 1:
        named = table[column] != "euler"
        table.loc[named, "method"] = table["method"][named] + ", " + table[column][named]
    return table


def best_integrators(table, cost: str = "wall_s") -> list[str]:
    """Per method run with several integrators: the wall time each needs (:func:`cost_at`)
    to reach the smallest |error| of the method's Euler runs, the cheapest named."""
    column, sentences = "solver.integrator", []
    if column not in table or table[column].nunique() < 2:
        return sentences
    for base, group in table.groupby("base method", sort=False):
        euler = group[group[column] == "euler"]
        if group[column].nunique() < 2 or not len(euler):
            continue
        error = float(euler["error"].abs().min())
        costs = {name: cost_at(runs, error, cost) for name, runs in group.groupby(column)}
        best = min(costs, key=lambda name: (np.nan_to_num(costs[name][1], nan=np.inf)))
        sentences.append(
            f"{base}: to reach |error| {percent(error)[1:]} "
            + ", ".join(f"{name} needs {wall:.3g} s at spacing {spacing:.3g} ({how})"
                        for name, (spacing, wall, how) in costs.items())
            + f": best {best}." + euler_time_error(group))
    return sentences


def band_against_full(table, cost: str = "wall_s") -> list[str]:
    """Per narrow-band method with full-domain runs of its kernel beside it: each band run's
    |error| and wall time against the full-domain Euler run nearest it in wall time."""
    if "band" not in table or not table["band"].any():
        return []
    full = table[~table["band"]]
    if "solver.integrator" in full:
        full = full[full["solver.integrator"] == "euler"]
    sentences = []
    for name, band in table[table["band"]].groupby("method", sort=False):
        beside = full[full["method"] == band["domain method"].iloc[0]]
        if not len(beside):
            continue
        parts = []
        for _, run in band.sort_values("resolution", ascending=False).iterrows():
            near = beside.loc[(beside[cost] - run[cost]).abs().idxmin()]
            parts.append(f"at {run['resolution']:g} |error| {percent(run['error'])[1:]} in "
                         f"{run[cost]:.3g} s (the full domain at {near['resolution']:g}: "
                         f"{percent(near['error'])[1:]} in {near[cost]:.3g} s)")
        sentences.append(f"{name}: " + "; ".join(parts) + ".")
    return sentences


def euler_time_error(group) -> str:
    """Euler's tip against the highest-order integrator's at the same spacing, the finest
    both ran (the time error Euler's total error carries there, its spatial error apart)."""
    column, tip = "solver.integrator", latest(group)
    other = group[group[column] != "euler"]
    pairs = group[group[column] == "euler"].merge(other, on="resolution",
                                                  suffixes=("", " other"))
    if not len(pairs):
        return ""
    finest = pairs.loc[pairs["resolution"].idxmin()]
    return (f" Euler's time error at spacing {finest['resolution']:g} (against "
            f"{finest[column + ' other']}): {percent(finest[tip] / finest[tip + ' other'] - 1)}"
            f"; the other's own error there: {percent(finest['error other'])}.")


#: the |tip(0.2) error| levels the report names the cheapest run for
ERROR_LEVELS = (0.01, 0.005, 0.0025)


def cheapest_at_levels(table, levels=ERROR_LEVELS, baseline: str = "FD 9-point",
                       cost: str = "wall_s") -> list[str]:
    """Per error level: the cheapest run (wall time) of any method within it, measured, and
    what ``baseline`` needs for it (:func:`cost_at`: measured, or extrapolated with its
    observed order and labelled so), as a factor of the cheapest run's time."""
    sentences = []
    fd = table[table["method"] == baseline]
    for level in levels:
        within = table[table["error"].abs() <= level]
        if not len(within):
            sentences.append(f"No run is within {percent(level)[1:]}.")
            continue
        best = within.loc[within[cost].idxmin()]
        sentence = (f"Within {percent(level)[1:]} the cheapest run is {best['method']} at "
                    f"{best['resolution']:g} ({best[cost]:.3g} s, error "
                    f"{percent(best['error'])})")
        if len(fd):
            spacing, wall, how = cost_at(fd, level, cost)
            sentence += (f"; {baseline} needs spacing {spacing:.3g} and {wall:.3g} s "
                         f"({how}: {wall / best[cost]:.3g}x)")
        sentences.append(sentence + ".")
    return sentences


#: what each cost column is, for the report's intro and axes
COST_NAMES = {"cpu_s": "CPU seconds", "wall_s": "wall seconds"}


def cost_column(table) -> str:
    """``cpu_s`` where every run recorded its process's CPU seconds (``cpu_seconds``), else
    ``wall_s``. Why: on a machine that other work shares, a one-thread run's wall time is
    stretched by the others' share of the cores, by a factor that changes from run to run;
    its CPU seconds are what the run itself cost (with one Numba thread, about its wall time
    on an idle machine)."""
    if "cpu_s" in table and len(table) and table["cpu_s"].notna().all():
        return "cpu_s"
    return "wall_s"


def main(dirs, reference, target, time) -> None:
    table = read_runs(*dirs, reference=reference, ref_time=time)
    table = with_resolution(table[table["status"] == "completed"])
    cost = cost_column(table)
    table = fastest_of_repeats(table, cost).sort_values(["method", "resolution"])
    table = label_runs(table[table["error"].notna()])
    report = Report(dirs[0], "Speed against error on the dendrite",
                    f"`error`: tip at t = {time:g} against {reference:g}; the cost is each "
                    f"run's {COST_NAMES[cost]} (`{cost}`; `wall_s` = build + spectrum + time "
                    "loop (+ setup), `cpu_s` its process's CPU time); one row per "
                    "configuration (a configuration run twice: its cheaper run). Measured on "
                    "the machine that ran the sweep, Numba threads as each result's "
                    "`numba_threads`.")
    report.table(shown(table, ["particles.spacing", "resolution", *DENDRITE_COLUMNS,
                               "cpu_s", "compile_s"]))
    front = pareto_front(table[cost], table["error"])
    figure, axes = subplots(1, 2, size=(7.0, 5.6))
    curves(axes[0, 0], table, cost, "error", front=front)
    axes[0, 0].set_title(f"|tip({time:g}) error| against {COST_NAMES[cost]}")
    curves(axes[0, 1], table, "resolution", cost)
    axes[0, 1].set_title(f"{COST_NAMES[cost]} against psi's spacing")
    goal = table[table["method"] == target]
    front_names = ", ".join(f"{m} at {s:g}" for m, s in
                            table[front].sort_values(cost)[["method", "resolution"]].to_numpy())
    if len(goal):
        run = goal.loc[goal["resolution"].idxmin()]
        error = abs(run["error"])
        parts = []
        for name in ("FD 9-point", "FD 5-point"):
            group = table[table["method"] == name]
            if not len(group):
                continue
            spacing, seconds, how = cost_at(group, error, cost)
            parts.append(f"{name} needs spacing {spacing:.3g} and {seconds:.3g} s ({how}, "
                         f"{seconds / run[cost]:.3g}x)")
        sentence = (f"{target} reaches |error| {percent(error)[1:]} at spacing "
                    f"{run['resolution']:g} in {run[cost]:.3g} s; to match it "
                    + "; ".join(parts) + ".")
    else:
        sentence = ""
    sentence += f" Pareto front (by cost): {front_names}."
    report.figure(figure, "speed_vs_error", " ".join([
        *cheapest_at_levels(table, cost=cost), sentence.strip(),
        *best_integrators(table, cost), *band_against_full(table, cost)]))
    report.write()


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dirs", nargs="+")
    parser.add_argument("--reference", type=float, default=REFERENCE_TIP)
    parser.add_argument("--target", default="MLS-S4", help="the method whose finest error FD "
                        "is asked to match")
    parser.add_argument("--time", type=float, default=0.2)
    args = parser.parse_args()
    main(args.dirs, args.reference, args.target, args.time)
