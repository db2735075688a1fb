"""Report of study ``kr_steady_tip``: the Karma-Rappel steady tip (Delta = 0.55, D = 2,
eps4 = 0.05) against sharp-interface theory, V d0 / D = 0.0170 and R = 2 D P / V, for each
band spacing and theta0 = 0 and 45 degrees, with the box, heat-particle and stencil checks.
The grid is the runs with U on the band (``narrow_band.fine_heat``) and the isotropic band
stencil (``narrow_band.stencil``) where the directories hold any, the coarsest heat particles
and the smallest box; every other run is a check against its twin.

    python reports/kr_steady_tip.py multirun/kr_steady_tip/<date> [more sweep dirs]

Writes report.md and its figures into the first directory.
"""

from __future__ import annotations

import sys

import numpy as np
import pandas as pd

from sphpf.io import load
from sphpf.report import Report, observed_order, percent, read_runs, subplots, tip_parabola

THEORY = 0.0170  # V d0 / D of solvability theory (KR 1998), as the scene's
PECLET = 0.2569  # the 2D Ivantsov P of Delta = 0.55
DEPTHS = (2.0, 4.0, 8.0, 16.0, 32.0, 64.0)  # W0 behind the tip read by the parabola fits
COLUMNS = {"band_spacing": "band", "model.theta0": "theta0", "box": "box",
           "particle_spacing": "heat", "fine_heat": "U on band", "stencil": "stencil",
           "steady_velocity_d0_over_D": "V d0/D",
           "steady_velocity_error": "V error", "steady_velocity_change": "V change, last tenth",
           "steady_tip_radius": "R", "steady_tip_radius_error": "R error",
           "steady_peclet": "P = R V / 2D", "t_end": "t end", "loop_s": "loop s",
           "band_nodes": "band nodes", "wall_disturbance": "wall dU", "status": "status"}


def run_numbers(path: str) -> dict:
    """What the table needs beyond the scalars: spacings, box, time, cost, and how far the
    melt at the far walls (x = L or y = L) has moved from Delta by the end."""
    ds = load(path)
    length = float(ds.x.max())
    far = (ds.x.values > length - 1e-6 * length) | (ds.y.values > length - 1e-6 * length)
    U = ds["T"].values[-1]
    median = float(np.median(U[far])) if far.any() else np.nan
    return {"band_spacing": float(ds.attrs["band_spacing"]),
            "particle_spacing": float(ds.attrs["particle_spacing"]), "box": length,
            "fine_heat": ds.attrs.get("fine_heat", "off"),
            "t_end": float(ds.t.values[-1]), "loop_s": float(ds.attrs["loop_seconds"]),
            "band_nodes": int(ds.band_particles.values[-1]),
            "wall_disturbance": float(np.abs(U[far] - median).max()) if far.any() else np.nan}


def main(dirs: list[str]) -> None:
    table = read_runs(*dirs)
    done = table[table["status"] == "completed"].copy()
    extra = pd.DataFrame([run_numbers(p) for p in done["result"]], index=done.index)
    done = done.drop(columns=[c for c in extra if c in done]).join(extra)
    # the band stencil from the run's config (runs from before the key: plain)
    done["stencil"] = done.get("narrow_band.stencil", pd.Series(index=done.index,
                                                                dtype=object)).fillna("plain")
    done = done.sort_values(["box", "fine_heat", "stencil", "particle_spacing", "model.theta0",
                             "band_spacing"])
    fine = "on" if (done["fine_heat"] == "on").any() else "off"
    stencil = "isotropic" if (done["stencil"] == "isotropic").any() else "plain"
    grid = done[(done["box"] == done["box"].min()) & (done["fine_heat"] == fine) &
                (done["stencil"] == stencil) &
                (done["particle_spacing"] == done["particle_spacing"].max())]
    report = Report(dirs[0], "The Karma-Rappel steady tip against sharp-interface theory",
                    "Delta = 0.55, D = 2 (lambda = 3.19), eps4 = 0.05, d0 = 0.2770 W0. Theory "
                    f"(solvability, Karma & Rappel 1998): V d0 / D = {THEORY}, R = 2 D P / V = "
                    "8.37 W0 with the Ivantsov P = 0.2569. V: slope of the tip position over "
                    "the last 100 tau0; R: a parabola fitted to the phi = 0 contour within "
                    "4 W0 of the tip, averaged over the last 100 tau0. `band`, `heat`, `box`: "
                    "band node spacing, heat particle spacing, box side (W0); `U on band`: "
                    "U stepped on the band's nodes too (narrow_band.fine_heat); `stencil`: the "
                    "band's lattice weights as the kernel gives them (plain) or corrected to an "
                    "isotropic leading error (isotropic, narrow_band.stencil); `wall dU`: the "
                    "largest |U - U_median| on the far walls at the end. One row per run.")
    shown = done[[c for c in COLUMNS if c in done]].rename(columns=COLUMNS)
    for name in ("V error", "V change, last tenth", "R error"):
        shown[name] = shown[name].map(percent)
    report.table(shown)

    figure, axes = subplots(1, 2, size=(6.0, 4.4))
    spacings = sorted(grid["band_spacing"].unique())
    for _, row in grid.iterrows():
        ds = load(row["result"])
        theta = row["model.theta0"]
        style = "-" if theta == 0 else "--"
        label = f"band {row['band_spacing']:g}, {theta:g} deg"
        color = f"C{spacings.index(row['band_spacing'])}"
        d0_over_D = ds.attrs["capillary_length"] / 2.0
        axes[0, 0].plot(ds.t.values, ds.tip_velocity.values * d0_over_D, style, color=color,
                        label=label)
        axes[0, 1].plot(ds.t.values, ds.tip_radius.values, style, color=color, lw=0.8,
                        label=label)
    for k, (_, row) in enumerate(done.drop(grid.index).iterrows()):  # the checks: dotted
        ds = load(row["result"])
        axes[0, 0].plot(ds.t.values, ds.tip_velocity.values * ds.attrs["capillary_length"] / 2.0,
                        ":", color=f"C{len(spacings) + k}",
                        label=f"band {row['band_spacing']:g}, {row['model.theta0']:g} deg, heat "
                              f"{row['particle_spacing']:g}, box {row['box']:g}, U on band "
                              f"{row['fine_heat']}, {row['stencil']}")
    for ax, value, name in ((axes[0, 0], THEORY, "V d0 / D"), (axes[0, 1], 8.372, "R / W0")):
        ax.axhline(value, color="k", lw=1.5, alpha=0.6, label="theory")
        ax.set_xlabel("t / tau0")
        ax.set_ylabel(name)
        ax.grid(True, alpha=0.3)
    axes[0, 0].axhspan(0.98 * THEORY, 1.02 * THEORY, color="k", alpha=0.08, label="theory +-2 %")
    axes[0, 0].set_ylim(0.9 * THEORY, 1.35 * THEORY)
    axes[0, 1].set_ylim(0.4 * 8.372, 1.3 * 8.372)
    axes[0, 0].legend(fontsize=7)
    finest = grid[grid["band_spacing"] == grid["band_spacing"].min()]
    report.figure(figure, "velocity_radius",
                  "V d0 / D and the tip radius (the parabola within 4 W0 of the tip) against "
                  "time (solid: theta0 = 0, dashed: 45, dotted: the checks). "
                  + convergence(grid) + " " + orientation(grid) + " " + steadiness(done) + " "
                  + radius_sentence(finest))

    report.text(depth_table(finest))
    checks = checks_sentence(done, grid)
    figure, axes = subplots(1, 2, size=(5.2, 5.0))
    for ax, row in zip(axes[0], [finest.iloc[0], done.sort_values("box").iloc[-1]], strict=True):
        ds = load(row["result"])
        image = ax.tricontourf(ds.x.values, ds.y.values, ds["T"].values[-1], levels=31,
                               cmap="inferno")
        ax.plot(ds.contour_x.values, ds.contour_y.values, color="c", lw=0.7)
        figure.colorbar(image, ax=ax, shrink=0.8, label="U")
        ax.set_aspect("equal")
        ax.set_title(f"U and phi = 0 at t = {row['t_end']:g}: band {row['band_spacing']:g}, "
                     f"box {row['box']:g}", fontsize=8)
    report.figure(figure, "box", checks)
    report.write()


def final_lines(ds) -> list[np.ndarray]:
    """The final phi = 0 contour's lines (NaN rows between them in the file)."""
    points = np.column_stack([ds.contour_x.values, ds.contour_y.values])
    breaks = np.flatnonzero(np.isnan(points[:, 0]))
    return [line[np.isfinite(line[:, 0])] for line in np.split(points, breaks)]


def depth_table(finest: pd.DataFrame) -> str:
    """The parabola's radius against how far behind the tip the fit reads, on the final
    contour of each finest run, against the Ivantsov radius of the run's own V."""
    rows = []
    for _, row in finest.iterrows():
        ds = load(row["result"])
        lines, tip = final_lines(ds), float(ds.tip_position.values[-1])
        ivantsov = 2.0 * 2.0 * PECLET / row["steady_velocity"]
        for depth in DEPTHS:
            radius = tip_parabola(lines, np.radians(row["model.theta0"]), tip, depth)[0]
            rows.append({"theta0": row["model.theta0"], "depth": depth, "R": radius,
                         "R / (2 D P / V)": radius / ivantsov})
    table = pd.DataFrame(rows).pivot_table(index="depth", columns="theta0",
                                           values=["R", "R / (2 D P / V)"])
    table.columns = [f"{name}, {theta:g} deg" for name, theta in table.columns]
    deepest = table.iloc[-1, len(table.columns) // 2:]
    return ("The tip radius depends on how far behind the tip the parabola is fitted (final "
            "contour of the finest runs; `2 D P / V`: the Ivantsov radius of the run's own "
            "steady V). Near the tip the fit reads the tip's own curvature, sharper than the "
            "Ivantsov parabola (the stiffness 1 - 15 eps4 = 0.25 is lowest at the tip); read "
            f"{DEPTHS[-1]:g} W0 back it is " + ", ".join(f"{v:.3f}" for v in deepest) +
            " of the Ivantsov radius, so the shape behind the tip is the Ivantsov parabola "
            "of the measured V.\n\n" + table.reset_index().to_markdown(index=False,
                                                                      floatfmt=".4g"))


def convergence(grid: pd.DataFrame) -> str:
    parts = []
    for theta, group in grid.groupby("model.theta0"):
        group = group.sort_values("band_spacing")
        values = ", ".join(f"{v:.5f} ({percent(e)}) at {h:g}" for v, e, h in
                           zip(group["steady_velocity_d0_over_D"],
                               group["steady_velocity_error"], group["band_spacing"],
                               strict=True))
        order = observed_order(group["band_spacing"], group["steady_velocity_error"].abs())
        parts.append(f"theta0 = {theta:g}: V d0 / D = {values} (observed order of the error "
                     f"{order:.2g})")
    return "Steady values, " + "; ".join(parts) + "."


def orientation(grid: pd.DataFrame) -> str:
    by = grid.pivot_table(index="band_spacing", columns="model.theta0",
                          values="steady_velocity")
    if not {0.0, 45.0} <= set(by.columns):
        return ""
    shift = (by[45.0] - by[0.0]) / by[0.0]
    return ("Orientation: V at 45 degrees against 0 differs by "
            + ", ".join(f"{percent(v)} at band {h:g}" for h, v in shift.items()) + ".")


def steadiness(done: pd.DataFrame) -> str:
    change = done["steady_velocity_change"].abs()
    return (f"Over the last tenth of each run V changes by at most {100 * change.max():.2f} % "
            f"({'every run' if (change < 0.005).all() else 'not every run'} under 0.5 %).")


def radius_sentence(finest: pd.DataFrame) -> str:
    return ("At the finest band the tip radius is " + ", ".join(
        f"{r:.3g} W0 ({percent(e)} against 8.37; P = R V / 2D = {p:.3f})" for r, e, p in
        zip(finest["steady_tip_radius"], finest["steady_tip_radius_error"],
            finest["steady_peclet"], strict=True)) + ".")


def checks_sentence(done: pd.DataFrame, grid: pd.DataFrame) -> str:
    """The box, the stencil, U on the band and the heat particles: each check run against
    the grid run of its band spacing and theta0, naming every key in which they differ."""
    parts = []
    for _, row in done.drop(grid.index).iterrows():
        twin = grid[(grid["band_spacing"] == row["band_spacing"]) &
                    (grid["model.theta0"] == row["model.theta0"])]
        if twin.empty:
            continue
        base = twin.iloc[0]
        what = []
        if row["box"] != base["box"]:
            what.append(f"box {row['box']:g} against {base['box']:g}")
        if row["stencil"] != base["stencil"]:
            what.append(f"the {row['stencil']} stencil against the {base['stencil']}")
        if row["fine_heat"] != base["fine_heat"]:
            what.append(f"U on the band {row['fine_heat']} against {base['fine_heat']}")
        if row["particle_spacing"] != base["particle_spacing"]:
            what.append(f"heat particles at {row['particle_spacing']:g} against "
                        f"{base['particle_spacing']:g}")
        change = row["steady_velocity"] / base["steady_velocity"] - 1.0
        part = (f"{' and '.join(what) or 'a repeat'} (band {row['band_spacing']:g}, theta0 = "
                f"{row['model.theta0']:g}) moves the steady V by {percent(change)}, its error "
                f"against theory from {percent(base['steady_velocity_error'])} to "
                f"{percent(row['steady_velocity_error'])}")
        if len(what) == 1 and row["particle_spacing"] != base["particle_spacing"]:
            errors = (base["steady_velocity_error"], row["steady_velocity_error"])
            order = np.log(errors[0] / errors[1]) / np.log(base["particle_spacing"] /
                                                           row["particle_spacing"])
            part += f" (order {order:.2g} if the heat particles carry all of it)"
        parts.append(part)
    walls = done["wall_disturbance"].max()
    return ("The checks: " + ("; ".join(parts) + "; " if parts else "") +
            f"at the end U on the far walls is within {walls:.2g} of its median.")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
