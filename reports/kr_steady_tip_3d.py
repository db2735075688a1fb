"""Report of study ``kr_steady_tip_3d``: the 3D Karma-Rappel steady tip on the 3D narrow band
against Karma & Rappel's Table I (PRL 77, 4050, 1996; Delta = 0.45): the Peclet number
``P = rho V / 2D`` and the selection constant ``sigma* = 2 D d0 / (rho^2 V)`` of each run,
their drift, the nearest far wall's distance in diffusion lengths, the cost; the tip radius against
the depth its parabola reads on the band's final phi (``phi_fine``), in the planes z = 0
(through the fins, along [010]) and y = z (between them, along [011]); the 3D Ivantsov P of
Delta (``Delta = P e^P E1(P)``) beside them; figures of V and rho against time and the
unfolded crystal.

    python reports/kr_steady_tip_3d.py multirun/kr_steady_tip_3d/<date> [more sweep dirs]

Writes report.md and its figures into the first directory.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pandas as pd
import yaml
from scipy.interpolate import RegularGridInterpolator
from scipy.optimize import brentq
from scipy.special import exp1

from sphpf.io import load
from sphpf.report import (
    Report,
    axis_tip_curvature_radius,
    draw_crystal,
    isocontour,
    percent,
    read_runs,
    subplots,
    tip_parabola,
)

#: Karma & Rappel 1996, Table I at Delta = 0.45: their phase field and numerical solvability
REFERENCES = {"phase field": (0.312, 0.063), "numerical solvability": (0.324, 0.0578)}
DEPTHS = (2.0, 4.0, 8.0, 16.0, 32.0)  # W0 behind the tip read by the parabola fits
STEADY = 0.005  # the steadiness: V changes by less than this over the last tenth
WALL_LENGTHS = 6.0  # the issue's far walls' distance, in diffusion lengths D / V
COLUMNS = {"model.eps4": "eps4", "band": "band", "heat": "heat", "box": "box", "t_end": "t end",
           "steady_velocity": "V", "steady_velocity_change": "V change, last tenth",
           "rho": "rho", "P": "P", "P error": "P error", "sigma": "sigma*",
           "sigma error": "sigma* error", "rho_wide": "rho wide", "P_wide": "P wide",
           "sigma_wide": "sigma* wide", "rho_tip": "rho tip", "P_tip": "P tip",
           "sigma_tip": "sigma* tip", "P_tip error": "P tip error",
           "sigma_tip error": "sigma* tip error", "wall_lengths": "wall / (D/V)",
           "band_nodes": "band nodes", "wall_s": "wall s", "peak_GB": "peak GB",
           "status": "status"}


def ivantsov_peclet(undercooling: float) -> float:
    """The P of the 3D Ivantsov paraboloid of revolution: ``Delta = P e^P E1(P)``."""
    return brentq(lambda p: p * math.exp(p) * exp1(p) - undercooling, 1e-6, 50.0)


def run_numbers(path: str) -> dict:
    """A run's steady values, the wide fit's, the nearest wall's distance and the cost."""
    ds = load(path)
    config = yaml.safe_load(ds.attrs["config"])
    diffusivity, window = config["model"]["diffusivity"], config["scene"]["velocity_window"]
    d0 = float(ds.attrs["capillary_length"])
    velocity = float(ds.steady_velocity)
    t = ds.t.values
    last = t >= t[-1] - window
    rho, rho_wide = float(ds.steady_tip_radius), float(np.nanmean(ds.tip_radius_wide[last]))
    length, width = float(ds.x.max()), float(ds.y.max())
    # the walls the x arm's tip faces: the far one ahead, x = L, and the sides y, z = W at
    # W from its axis
    nearest_wall = min(length - float(ds.tip_phi0.values[-1]), width)
    numbers = {"diffusivity": diffusivity, "d0": d0, "band": float(ds.attrs["band_spacing"]),
               "heat": float(ds.attrs["particle_spacing"]),
               "box": f"{length:g}" if width == length else f"{length:g} x {width:g}",
               "t_end": float(t[-1]), "rho": rho, "rho_wide": rho_wide,
               "rho_tip": tip_curvature_radius(ds),
               "rho_tip_diagonal": tip_curvature_radius(ds, diagonal=True),
               "wall_lengths": nearest_wall * velocity / diffusivity,
               "band_nodes": int(ds.band_particles.values[-1]),
               "tip_end": float(ds.tip_phi0.values[-1]),
               "wall_s": float(ds.attrs["wall_seconds"]),
               "peak_GB": float(ds.attrs["peak_memory_kb"]) / 1e6}
    for suffix, radius in (("", rho), ("_wide", rho_wide), ("_tip", numbers["rho_tip"])):
        numbers["P" + suffix] = radius * velocity / (2.0 * diffusivity)
        numbers["sigma" + suffix] = 2.0 * diffusivity * d0 / (radius**2 * velocity)
    return numbers


def tip_curvature_radius(ds, diagonal: bool = False) -> float:
    """The tip's own radius of curvature on the band's final phi (``phi_fine``), from its
    rows along x on the axis and one and two nodes off it in the plane z = 0 (``diagonal``:
    in the plane y = z, nodes sqrt 2 spacings apart): the contour's bend over the last
    0.1 W0 of the tip (:func:`sphpf.diagnostics.axis_tip_curvature_radius`)."""
    field, x = ds.phi_fine.values, ds.fine_x.values  # [x, y, z]
    step = float(x[1] - x[0]) * (math.sqrt(2.0) if diagonal else 1.0)
    rows = [field[:, j, j if diagonal else 0] for j in range(3)]
    return axis_tip_curvature_radius(rows, x, (0.0, step, 2.0 * step))


def plane_lines(ds, diagonal: bool) -> list[np.ndarray]:
    """The final phi = 0 contour of ``phi_fine`` in the plane z = 0 (``diagonal`` False:
    the band's nodes lie on it) or y = z (phi interpolated trilinearly on a lattice of the
    band's spacing along the diagonal), mirrored across the x axis."""
    field = ds.phi_fine.values  # [x, y, z]
    x, y = ds.fine_x.values, ds.fine_y.values
    if diagonal:
        # the diagonal's samples at the band's spacing s, to the nearer of the y and z ends
        z = ds.fine_z.values
        s = y[y <= math.sqrt(2.0) * min(y[-1], z[-1])]
        xx, ss = np.meshgrid(x, s / math.sqrt(2.0), indexing="ij")
        sampler = RegularGridInterpolator((x, y, z), field)
        plane = sampler(np.column_stack([xx.ravel(), ss.ravel(), ss.ravel()])).reshape(xx.shape)
        y = s
    else:
        plane = field[:, :, 0]
    plane = plane.T  # [y, x]
    return isocontour(np.vstack([plane[:0:-1], plane]), x, np.concatenate([-y[:0:-1], y]), 0.0)


def depth_table(row: pd.Series) -> pd.DataFrame:
    """rho, P and sigma* against the fit's depth, in both planes, on the final phi."""
    ds = load(row["result"])
    tip = float(ds.tip_phi0.values[-1])
    records = []
    for plane, diagonal in (("z = 0", False), ("y = z", True)):
        lines = plane_lines(ds, diagonal)
        for depth in DEPTHS:
            radius = tip_parabola(lines, 0.0, tip, depth)[0]
            records.append({"plane": plane, "depth": depth, "rho": radius,
                            "P": radius * row["steady_velocity"]
                            / (2.0 * row["diffusivity"]),
                            "sigma*": 2.0 * row["diffusivity"] * row["d0"]
                            / (radius**2 * row["steady_velocity"])})
    return pd.DataFrame(records)


def verdict(row: pd.Series) -> str:
    """The issue's four targets on one run, each stated with its number."""
    parts = [f"P = {row['P']:.4f} ({percent(row['P error'])} against 0.312: "
             f"{'within' if abs(row['P error']) <= 0.03 else 'outside'} 3 %)",
             f"sigma* = {row['sigma']:.4f} ({percent(row['sigma error'])} against 0.063: "
             f"{'within' if abs(row['sigma error']) <= 0.05 else 'outside'} 5 %)",
             f"V changes by {percent(row['steady_velocity_change'])} over the last tenth "
             f"({'steady' if abs(row['steady_velocity_change']) < STEADY else 'not steady'} "
             "to 0.5 %)",
             f"the nearest far wall {row['wall_lengths']:.2f} diffusion lengths from the "
             f"tip ({'at least' if row['wall_lengths'] >= WALL_LENGTHS else 'under'} 6)",
             f"{row['wall_s'] / 3600:.2f} h wall, {row['peak_GB']:.2f} GB peak",
             f"with the tip's own radius of curvature {row['rho_tip']:.2f} W0 (the "
             f"diagonal plane's {row['rho_tip_diagonal']:.2f}): P = {row['P_tip']:.4f} "
             f"({percent(row['P_tip error'])}), sigma* = {row['sigma_tip']:.4f} "
             f"({percent(row['sigma_tip error'])})"]
    return (f"eps4 = {row['model.eps4']:g}, band {row['band']:g} W0 over heat "
            f"{row['heat']:g}, box {row['box']}, to t = {row['t_end']:g}: "
            + "; ".join(parts) + ".")


def main(dirs: list[str]) -> None:
    table = read_runs(*dirs)
    # completed runs, and interrupted ones with their records up to the stop
    done = table[(table["status"] == "completed")
                 | table["status"].str.startswith("interrupted")].copy()
    extra = pd.DataFrame([run_numbers(p) for p in done["result"]], index=done.index)
    done = done.drop(columns=[c for c in extra if c in done]).join(extra)
    done = done.sort_values(["model.eps4", "band", "box", "t_end"])
    phase_field_p, phase_field_sigma = REFERENCES["phase field"]
    done["P error"] = done["P"] / phase_field_p - 1.0
    done["sigma error"] = done["sigma"] / phase_field_sigma - 1.0
    done["P_tip error"] = done["P_tip"] / phase_field_p - 1.0
    done["sigma_tip error"] = done["sigma_tip"] / phase_field_sigma - 1.0
    undercooling = -float(done["model.undercooling"].iloc[0])
    ivantsov = ivantsov_peclet(undercooling)
    references = "; ".join(f"{name}: P = {p}, sigma* = {s}" for name, (p, s) in
                           REFERENCES.items())
    report = Report(dirs[0], "The 3D Karma-Rappel steady tip on the narrow band",
                    f"Delta = {undercooling:g}, eps4 as each row says (the study's 0.0171 "
                    "raw: the band's stencil reads an input 0.0171 as 0.017093 on the 3D "
                    "anisotropy test), D = 2 (lambda = 3.19, d0 = 0.2770 W0), a sphere seed "
                    "at the octant's corner; phi and U on the band (`band`, W0), U on heat "
                    "particles everywhere (`heat`), the octant's edges `box` (L, or L along x "
                    "by W across). V: the slope of "
                    "the tip along x over the last 100 tau0; rho: a parabola fitted to the "
                    "phi = 0 contour of the plane z = 0 within scene.fit_depth = 4 W0 of the "
                    "tip (`wide`: within 10 W0), averaged over the last 100 tau0; `rho "
                    "tip`: the tip's own radius of curvature on the final phi (the contour's "
                    "bend over the last 0.1 W0 of the tip, the planes z = 0 and y = z "
                    "agreeing; one snapshot); "
                    "P = rho V / 2D, sigma* = 2 D d0 / "
                    f"(rho^2 V). Karma & Rappel 1996, Table I: {references}. The 3D Ivantsov "
                    f"paraboloid of Delta = {undercooling:g} has P = {ivantsov:.4f}. `wall / "
                    "(D/V)`: the distance in diffusion lengths from the tip to the nearer of "
                    "the wall ahead (x = L) and the side walls (W from the x axis).")
    shown = done[[c for c in COLUMNS if c in done]].rename(columns=COLUMNS)
    for name in ("V change, last tenth", "P error", "sigma* error", "P tip error",
                 "sigma* tip error"):
        shown[name] = shown[name].map(percent)
    report.table(shown)
    report.text(" ".join(verdict(row) for _, row in done.iterrows()))

    for _, row in done.iterrows():
        depths = depth_table(row)
        wide = depths[depths["depth"] == DEPTHS[-1]].set_index("plane")
        report.text(
            f"eps4 = {row['model.eps4']:g}: the tip radius against the depth the parabola "
            "reads, on the run's final phi (plane z = 0 through the x axis along [010]; "
            "y = z between the fins, along [011]; P and sigma* with the run's steady V). "
            "Near the tip the fit reads the tip's own curvature, deeper fits the shape "
            f"behind it. Read {DEPTHS[-1]:g} W0 back, P is "
            + ", ".join(f"{wide.loc[p, 'P']:.3f} ({p})" for p in wide.index)
            + f", against the Ivantsov {ivantsov:.3f}.\n\n"
            + depths.to_markdown(index=False, floatfmt=".4g"))

    figure, axes = subplots(1, 2, size=(6.0, 4.4))
    for k, (_, row) in enumerate(done.iterrows()):
        ds = load(row["result"])
        label = f"eps4 {row['model.eps4']:g}, box {row['box']}"
        axes[0, 0].plot(ds.t.values, ds.tip_velocity.values, color=f"C{k}", label=label)
        axes[0, 1].plot(ds.t.values, ds.tip_radius.values, color=f"C{k}", lw=0.8,
                        label=f"{label}, fit 4 W0")  # the study's fit_depth
        axes[0, 1].plot(ds.t.values, ds.tip_radius_wide.values, "--", color=f"C{k}", lw=0.8,
                        label=f"{label}, fit 10 W0")
    d0, diffusivity = done["d0"].iloc[0], done["diffusivity"].iloc[0]
    for k, (name, (p, s)) in enumerate(REFERENCES.items()):
        rho = d0 / (s * p)  # sigma* P = d0 / rho
        axes[0, 0].axhline(2.0 * diffusivity * p / rho, color="k", ls=("-", ":")[k], alpha=0.6,
                           label=f"KR 1996 {name}")
        axes[0, 1].axhline(rho, color="k", ls=("-", ":")[k], alpha=0.6,
                           label=f"KR 1996 {name}")
    for ax, name in ((axes[0, 0], "V [W0 / tau0]"), (axes[0, 1], "tip radius [W0]")):
        ax.set_xlabel("t / tau0")
        ax.set_ylabel(name)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    report.figure(figure, "velocity_radius",
                  "V and the tip radius against time; the black lines are Karma & Rappel's "
                  "V = 2 D P / rho and rho = d0 / (sigma* P) of Table I. "
                  + steadiness(done) + " " + trends(done))

    from matplotlib.figure import Figure

    figure = Figure(figsize=(5.6 * len(done), 5.6), dpi=120)
    for k, (_, row) in enumerate(done.iterrows()):
        axes = figure.add_subplot(1, len(done), k + 1, projection="3d")
        draw_crystal(axes, load(row["result"]), 0.0, True)
        axes.set_title(f"eps4 = {row['model.eps4']:g}: " + axes.get_title(), fontsize=9)
    report.figure(figure, "crystal",
                  "The runs' crystals at their end, the phi = 0 surface of the band's final "
                  "phi unfolded from the octant (" + ", ".join(
                      f"eps4 = {row['model.eps4']:g}: the tip along x at "
                      f"{row['tip_end']:.1f} W0, t = {row['t_end']:g}"
                      for _, row in done.iterrows()) + ").")
    report.write()


def trends(done: pd.DataFrame) -> str:
    """Which way V and rho move over each run's last tenth, and where V was slowest."""
    parts = []
    for _, row in done.iterrows():
        ds = load(row["result"])
        t, velocity, radius = ds.t.values, ds.tip_velocity.values, ds.tip_radius.values
        late = t >= t[-1] - 0.1 * (t[-1] - t[0])
        slowest = int(np.nanargmin(velocity))
        parts.append(f"eps4 = {row['model.eps4']:g}: V slowest at t = {t[slowest]:.0f} "
                     f"({velocity[slowest]:.4f}), rho {radius[late][0]:.2f} -> "
                     f"{radius[late][-1]:.2f} W0 over the last tenth")
    return "; ".join(parts) + "."


def steadiness(done: pd.DataFrame) -> str:
    change = done["steady_velocity_change"].abs()
    return (f"Over the last tenth of each run V changes by at most {100 * change.max():.2f} % "
            f"({'every run' if (change < STEADY).all() else 'not every run'} under 0.5 %).")


if __name__ == "__main__":
    main(sys.argv[1:])
