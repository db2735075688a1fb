"""Finite-difference baseline study of Kobayashi's model (paper section 4.3, Figs. 19-20).

Measures, with the FD solver of :mod:`sphpf.solvers.fd`:

1. which heat-equation reading grows Kobayashi's dendrite (DESIGN note 1);
2. the section 4.3 case ([0, 6]^2, 300 x 300, dt = 1e-4, 5000 steps, mode 4, a sharp seed of
   radius 0.1 at the centre) for theta0 = 0 and 45 degrees, with the 9-point Laplacian at the
   paper's dt and the 5-point one at a dt it accepts (its refusal of dt = 1e-4 is shown);
3. a grid refinement of the tip distance at t = 0.2 (dt scaled with dx^2), its Richardson
   limit and observed order.

Writes ``benchmarks/results/fd_study.md``, ``fd_study.csv`` and PNGs. Run single-threaded:

    NUMBA_NUM_THREADS=1 python benchmarks/fd_study.py [--quick] [--cache-dir DIR]

``--cache-dir`` keeps each run's records (small .npz, outside the repository) so that a rerun
rebuilds the report without recomputing.
"""

from __future__ import annotations

import argparse
import math
import os
import time
from dataclasses import asdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.optimize import brentq  # noqa: E402

from sphpf import diagnostics as dg  # noqa: E402
from sphpf.models.kobayashi import KobayashiParams, literal_heat_reading  # noqa: E402
from sphpf.solvers import fd, fd_initial, fd_loop  # noqa: E402

RESULTS = Path(__file__).parent / "results"
LENGTH = 6.0
SEED_RADIUS = 0.1
WALL_DISTANCE = 0.1


# --- runs -------------------------------------------------------------------------------------


def run_case(name, params, n, dt, steps, laplacian, record_every, cache, snapshot_steps=(),
             enforce=True, seed_width=0.0):  # fmt: skip
    """One FD run, or its cached records; returns a dict of arrays (+ the final psi, T)."""
    path = None if cache is None else cache / f"{name}.npz"
    if path is not None and path.exists():
        return dict(np.load(path, allow_pickle=False))
    start = time.perf_counter()
    message = ""
    x = (np.arange(n) + 0.5) * LENGTH / n
    psi0 = fd_initial.circular_seed(x, x, (LENGTH / 2, LENGTH / 2), SEED_RADIUS, seed_width)
    try:
        result = fd_loop.run_fd(
            params, n, n, LENGTH / n, dt, steps, laplacian, record_every, psi0=psi0,
            centre=(LENGTH / 2, LENGTH / 2), snapshot_steps=snapshot_steps,
            enforce_stable_dt=enforce,
        )  # fmt: skip
    except fd.BlowUpError as error:
        result, message = error.result, str(error)
    out = {
        "steps": result.steps, "time": result.time, "solid_fraction": result.solid_fraction,
        "tip_distance": result.tip_distance, "tip_arms": result.tip_arms,
        "arm_count": result.arm_count, "wall_gap": result.wall_gap,
        "psi_min": result.psi_min, "psi_max": result.psi_max, "psi": result.psi, "T": result.T,
        "checkerboard": np.array(checkerboard_amplitude(result.T)),
        "completed": np.array(result.completed), "message": np.array(message),
        "wall_time_s": np.array(time.perf_counter() - start), "dt": np.array(dt),
        "n": np.array(n), "laplacian": np.array(laplacian),
    }  # fmt: skip
    for step, psi in result.snapshots.items():
        out[f"snapshot_{step}"] = psi
    print(f"{name}: {out['wall_time_s']:.1f} s, completed={result.completed} {message}",
          flush=True)  # fmt: skip
    if path is not None:
        np.savez_compressed(path, **out)
    return out


def checkerboard_amplitude(T: np.ndarray) -> float:
    """Largest 2 x 2 checkerboard coefficient ``|T00 - T01 - T10 + T11| / 4`` of T.

    A resolved field gives ``dx^2 |T_xy| / 4`` (small); the grid's (pi, pi) mode gives its
    amplitude, wherever it sits.
    """
    c = 0.25 * (T[:-1, :-1] - T[:-1, 1:] - T[1:, :-1] + T[1:, 1:])
    return float(np.max(np.abs(c)))


def at_time(run, t):
    """Index of the record at time t."""
    k = int(np.argmin(np.abs(run["time"] - t)))
    assert abs(run["time"][k] - t) < 1e-9, (t, run["time"][k])
    return k


def wall_reach(run):
    """First record with the contour within WALL_DISTANCE of a wall, and the interpolated step."""
    gap = run["wall_gap"]
    hits = np.flatnonzero(gap <= WALL_DISTANCE)
    if len(hits) == 0:
        return None, None
    k = hits[0]
    s0, s1 = run["steps"][k - 1], run["steps"][k]
    g0, g1 = gap[k - 1], gap[k]
    return int(s1), float(s0 + (s1 - s0) * (g0 - WALL_DISTANCE) / (g0 - g1))


def arms_at(run, k):
    """Arm count of the stored psi at record k (records keep the count at each step)."""
    return int(run["arm_count"][k])


def compactness(run, k):
    """Solid area over the area of the tip circle (tips measured along theta0): 1 for a disc,
    4 / pi for a square whose faces the tip rays cross, 2 / pi for one with corners on them;
    well below that for thin arms."""
    area = run["solid_fraction"][k] * LENGTH**2
    return float(area / (math.pi * run["tip_distance"][k] ** 2))


# --- Richardson extrapolation -----------------------------------------------------------------


def richardson(h, f):
    """Limit and observed order from the three finest ``f(h) = f0 + C h^p`` samples."""
    h = np.asarray(h, dtype=float)[-3:]
    f = np.asarray(f, dtype=float)[-3:]
    ratio = (f[0] - f[1]) / (f[1] - f[2])

    def mismatch(p):
        return (h[0] ** p - h[1] ** p) / (h[1] ** p - h[2] ** p) - ratio

    try:
        p = brentq(mismatch, 0.05, 8.0)
    except ValueError:  # not monotone in h: no asymptotic range
        return math.nan, math.nan
    c = (f[1] - f[2]) / (h[1] ** p - h[2] ** p)
    return float(f[2] - c * h[2] ** p), float(p)


# --- figures ----------------------------------------------------------------------------------


def plot_pair(left, right, titles, path, contour_step=None, rotate=45.0):
    """psi of two runs and their 0.5 isocontours overlaid (the paper's Figs. 19-20)."""
    n = int(left["n"])
    x = (np.arange(n) + 0.5) * LENGTH / n
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.6), constrained_layout=True)
    for ax, run, title in zip(axes[:2], (left, right), titles, strict=True):
        ax.imshow(run["psi"], origin="lower", extent=(0, LENGTH, 0, LENGTH), vmin=0, vmax=1)
        ax.set_title(f"{title}, t = {float(run['time'][-1]):g}", fontsize=9)
    key = f"snapshot_{contour_step}"
    c = LENGTH / 2
    # the right run's contour turned by -rotate degrees about the centre: on a grid free of
    # orientation bias it would lie on the left run's
    turn = math.radians(-rotate)
    for run, colour, angle in zip((left, right), ("k", "r"), (0.0, turn), strict=True):
        psi = run[key] if contour_step is not None else run["psi"]
        for line in dg.isocontour(psi, x, x):
            xr = c + (line[:, 0] - c) * math.cos(angle) - (line[:, 1] - c) * math.sin(angle)
            yr = c + (line[:, 0] - c) * math.sin(angle) + (line[:, 1] - c) * math.cos(angle)
            axes[2].plot(xr, yr, colour, lw=0.8)
    axes[2].set_aspect("equal")
    axes[2].set_xlim(0, LENGTH)
    axes[2].set_ylim(0, LENGTH)
    step_text = "final" if contour_step is None else f"step {contour_step}"
    axes[2].set_title(f"psi = 0.5 at {step_text}: black {titles[0]}, red {titles[1]} "
                      f"turned by -{rotate:g} deg", fontsize=9)  # fmt: skip
    fig.savefig(path, dpi=60)
    plt.close(fig)


def plot_readings(kobayashi_run, literal_run, snapshots, t_snapshot, t_end, path):
    """psi of both heat readings at t_snapshot (before the walls) and at t_end."""
    fig, axes = plt.subplots(2, 2, figsize=(10, 10), constrained_layout=True)
    runs = (("Kobayashi reading (K = latent heat)", kobayashi_run, snapshots[0]),
            ("literal reading (K on lap T, L = 1)", literal_run, snapshots[1]))  # fmt: skip
    for row, (label, run, step) in zip(axes, runs, strict=True):
        for ax, psi, t in (
            (row[0], run[f"snapshot_{step}"], t_snapshot),
            (row[1], run["psi"], t_end),
        ):
            ax.imshow(psi, origin="lower", extent=(0, LENGTH, 0, LENGTH), vmin=0, vmax=1)
            ax.set_title(f"{label}, dt = {float(run['dt']):g}, t = {t:g}", fontsize=9)
    fig.savefig(path, dpi=60)
    plt.close(fig)


# --- the study --------------------------------------------------------------------------------


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller grids, for a smoke run")
    parser.add_argument("--cache-dir", type=Path, default=None)
    parser.add_argument("--max-n", type=int, default=600, help="finest refinement grid")
    args = parser.parse_args()
    cache = args.cache_dir
    if cache is not None:
        cache.mkdir(parents=True, exist_ok=True)
    RESULTS.mkdir(parents=True, exist_ok=True)
    threads = os.environ.get("NUMBA_NUM_THREADS", "(all cores)")
    shorten = 10 if args.quick else 1  # --quick: the same grids, a tenth of the time
    n300, steps300, dt300 = 300, 5000 // shorten, 1e-4
    t_end = steps300 * dt300
    lines: list[str] = []
    csv_rows: list[str] = ["case,theta0_deg,laplacian,n,dt,step,t,tip_distance,solid_fraction"]

    def emit(text=""):
        lines.append(text)

    emit("# FD baseline study: Kobayashi's model on the paper's section 4.3 case")
    emit()
    emit(f"Generated by `benchmarks/fd_study.py` (NUMBA_NUM_THREADS={threads}). Defaults of "
         f"`KobayashiParams`: {asdict(KobayashiParams())}.")  # fmt: skip
    emit(f"Domain [0, {LENGTH:g}]^2, cell-centred {n300} x {n300} grid (dx = {LENGTH / n300:g}), "
         f"sharp seed psi = 1 for r < {SEED_RADIUS:g} at the centre (3, 3), T = 0 everywhere "
         "(T_eq = 1, undercooling 1), zero-flux mirrored walls, explicit Euler.")  # fmt: skip
    emit()

    # -- 2. the section 4.3 case --------------------------------------------------------------
    def both_orientations(laplacian, dt, steps, record_every):
        """The section 4.3 case at theta0 = 0 and 45 degrees (cache names kob<L>_th<deg>_n300)."""
        return {theta_deg: run_case(
            f"kob{laplacian}_th{theta_deg}_n{n300}",
            KobayashiParams(theta0=math.radians(theta_deg)), n300, dt, steps, laplacian,
            record_every, cache, snapshot_steps=(steps * 2 // 5,),
        ) for theta_deg in (0, 45)}  # fmt: skip

    record9 = 50 // shorten
    runs9 = both_orientations(9, dt300, steps300, record9)
    dt5 = 0.625 * dt300  # D dt / dx^2 = 0.156 < 0.25; 8 of its steps are 5 of the paper's
    steps5 = round(t_end / dt5)
    record5 = round(record9 * dt300 / dt5)
    refusal5 = ""
    try:
        fd.check_dt(KobayashiParams(), LENGTH / n300, dt300, laplacian=5)
    except ValueError as error:
        refusal5 = str(error)
    runs5 = both_orientations(5, dt5, steps5, record5)
    forced5 = run_case(f"kob5_forced_th0_n{n300}", KobayashiParams(), n300, dt300, steps300, 5,
                       record9, cache, enforce=False)  # fmt: skip

    # -- 1. heat reading ----------------------------------------------------------------------
    literal = literal_heat_reading(KobayashiParams())
    refusal_literal = ""
    try:
        fd.check_dt(literal, LENGTH / n300, dt300, laplacian=9)
    except ValueError as error:
        refusal_literal = str(error)
    literal_forced = run_case(f"literal9_forced_n{n300}", literal, n300, dt300, steps300, 9,
                              record9, cache, enforce=False)  # fmt: skip
    dt_literal = 0.5 * dt300
    literal_steps = round(t_end / dt_literal)
    literal_run = run_case(
        f"literal9_n{n300}", literal, n300, dt_literal, literal_steps, 9, 2 * record9, cache,
        snapshot_steps=(literal_steps * 2 // 5,),
    )  # fmt: skip

    kob = runs9[0]
    t_early, t_late = 0.2 * t_end, 0.4 * t_end
    emit("## 1. Which heat-equation reading grows Kobayashi's dendrite")
    emit()
    emit("Kobayashi's reading: dT/dt = lap T + K dpsi/dt with K = latent_heat = 1.8. Literal "
         "reading of Eq. 31: dT/dt = K lap T + L dpsi/dt with K = 1.8, L = 1 "
         "(`literal_heat_reading`). 9-point Laplacian, theta0 = 0. Arms are counted on the "
         "psi = 0.5 contour (peaks of r(angle) with prominence > 0.3 of the largest radius); "
         "compactness = solid area / (pi tip^2) (1 for a disc, ~0.4 for this dendrite); "
         "checkerboard = largest |T00 - T01 - T10 + T11| / 4 over 2 x 2 blocks (a resolved "
         "field gives dx^2 |T_xy| / 4, a few 1e-3 here).")  # fmt: skip
    emit()
    emit("| reading | dt | t | arms | tip | solid fraction | compactness | wall gap |")
    emit("|---|---|---|---|---|---|---|---|")
    for label, run in (("Kobayashi", kob), ("literal", literal_run)):
        for t in (t_early, t_late, t_end):
            k = at_time(run, t)
            emit(f"| {label} | {float(run['dt']):g} | {t:g} | {arms_at(run, k)} | "
                 f"{run['tip_distance'][k]:.4f} | {run['solid_fraction'][k]:.4f} | "
                 f"{compactness(run, k):.3f} | {run['wall_gap'][k]:.3f} |")  # fmt: skip
    emit()
    emit("| run | completed | psi range (last record) | T checkerboard (last record) |")
    emit("|---|---|---|---|")
    lf = literal_forced
    for label, run in (("Kobayashi, dt = 1e-4", kob), (f"literal, dt = {dt_literal:g}",
                       literal_run), ("literal forced, dt = 1e-4", lf)):  # fmt: skip
        emit(f"| {label} | {bool(run['completed'])} | [{run['psi_min'][-1]:.3g}, "
             f"{run['psi_max'][-1]:.3g}] | {float(run['checkerboard']):.2e} |")  # fmt: skip
    emit()
    emit(f"The literal reading at the paper's dt = {dt300:g} is refused: `{refusal_literal}`")
    emit()
    emit(f"Forced past the check (`enforce_stable_dt=False`): "
         f"{str(lf['message']) or 'ran to the end'}")  # fmt: skip
    emit()
    k_kob = at_time(kob, t_late)
    k_lit = at_time(literal_run, t_early)
    emit(
        f"**Verdict: Kobayashi's reading.** With K = 1.8 as the latent heat (diffusivity 1) the "
        f"seed grows the classic dendrite: {arms_at(kob, k_kob)} primary arms along theta0 "
        f"with side branches (compactness {compactness(kob, k_kob):.2f}, solid fraction "
        f"{kob['solid_fraction'][k_kob]:.3f} at t = {t_late:g}), stable at the paper's "
        f"dt = {dt300:g} with the 9-point Laplacian. Read literally (K multiplying lap T, L = 1) "
        f"the paper's dt is over the explicit heat limit and the forced run blows up within "
        f"{int(lf['steps'][-1])} steps; at a stable dt = {dt_literal:g} it grows a compact, "
        f"nearly round blob, slightly squared along the axes, with no arms and no side "
        f"branches ({arms_at(literal_run, k_lit)} arms, compactness "
        f"{compactness(literal_run, k_lit):.2f} at t = {t_early:g}), which fills "
        f"{literal_run['solid_fraction'][at_time(literal_run, t_late)]:.0%} of the box by "
        f"t = {t_late:g} and {literal_run['solid_fraction'][-1]:.0%} by t = {t_end:g}: with "
        "latent heat 1 and diffusivity 1.8 the interface is hardly limited by heat removal, so "
        "no diffusion (Mullins-Sekerka) instability forms arms. The library uses Kobayashi's "
        "reading (`latent_heat` multiplies dpsi/dt, `conductivity_liquid/solid` default 1): "
        "DESIGN note 1 confirmed."
    )
    emit()
    plot_readings(kob, literal_run, (steps300 * 2 // 5, literal_steps * 2 // 5), 0.4 * t_end,
                  t_end, RESULTS / "fd_heat_readings.png")  # fmt: skip

    # -- 2. tables ------------------------------------------------------------------------------
    emit("## 2. Section 4.3: tip distance and solid fraction, theta0 = 0 and 45 degrees")
    emit()
    emit(f"5-point Laplacian at the paper's dt: refused: `{refusal5}`")
    emit()
    emit(f"So the 5-point runs use dt = {dt5:g} (D dt / dx^2 = {dt5 / (LENGTH / n300) ** 2:g}); "
         "rows are at equal times t (the 9-point step = t / 1e-4).")  # fmt: skip
    emit()
    emit("| step (dt=1e-4) | t | tip 9pt 0deg | tip 9pt 45deg | sf 9pt 0deg | sf 9pt 45deg "
         "| tip 5pt 0deg | tip 5pt 45deg | sf 5pt 0deg | sf 5pt 45deg |")  # fmt: skip
    emit("|---|---|---|---|---|---|---|---|---|---|")
    table_times = np.round(np.arange(0, t_end + 1e-12, t_end / 10), 10)
    for t in table_times:
        row = [f"{round(t / dt300)}", f"{t:g}"]
        for runs in (runs9, runs5):
            ks = {th: at_time(runs[th], t) for th in (0, 45)}
            row += [f"{runs[th]['tip_distance'][ks[th]]:.4f}" for th in (0, 45)]
            row += [f"{runs[th]['solid_fraction'][ks[th]]:.4f}" for th in (0, 45)]
        emit("| " + " | ".join(row) + " |")
    for runs, lap in ((runs9, 9), (runs5, 5)):
        for th in (0, 45):
            run = runs[th]
            for t in table_times:
                k = at_time(run, t)
                csv_rows.append(
                    f"sec4.3,{th},{lap},{n300},{float(run['dt']):g},{int(run['steps'][k])},"
                    f"{t:g},{run['tip_distance'][k]:.6f},{run['solid_fraction'][k]:.6f}"
                )
    emit()
    emit("| Laplacian | theta0 | dt | arm within 0.1 of a wall: first record step (interpolated "
         "step, t) | (tip45 - tip0) / tip0 at t = 0.1 | at t = 0.2 | arms at t = 0.2 | "
         "wall time [s] |")  # fmt: skip
    emit("|---|---|---|---|---|---|---|---|")
    for label, runs in (("9-point", runs9), ("5-point", runs5)):
        rel = {}
        for t in (0.1, 0.2):
            if t <= t_end:
                k0, k45 = at_time(runs[0], t), at_time(runs[45], t)
                tip0, tip45 = runs[0]["tip_distance"][k0], runs[45]["tip_distance"][k45]
                rel[t] = f"{(tip45 - tip0) / tip0:+.2%}"
        for th in (0, 45):
            run = runs[th]
            first, interp = wall_reach(run)
            dt = float(run["dt"])
            reach = f"never (closest {np.nanmin(run['wall_gap']):.3f})" if first is None else (
                f"{first} ({interp:.0f}, t = {interp * dt:.4f})")  # fmt: skip
            k02 = at_time(run, min(0.2, t_end))
            emit(f"| {label} | {th} | {dt:g} | {reach} | {rel.get(0.1, '-')} | "
                 f"{rel.get(0.2, '-')} | {arms_at(run, k02)} | "
                 f"{float(run['wall_time_s']):.0f} |")  # fmt: skip
    emit()
    ff = forced5
    emit(f"5-point forced at dt = {dt300:g} (`enforce_stable_dt=False`, theta0 = 0): "
         f"{str(ff['message']) or 'ran to the end'}; T checkerboard amplitude at its last "
         f"step {float(ff['checkerboard']):.2e} (9-point run at t = {t_end:g}: "
         f"{float(kob['checkerboard']):.2e}).")  # fmt: skip
    emit()
    snap9 = steps300 * 2 // 5
    plot_pair(runs9[0], runs9[45], ("theta0 = 0", "theta0 = 45"), RESULTS / "fd_sec43_9pt.png",
              contour_step=snap9)  # fmt: skip
    plot_pair(runs5[0], runs5[45], ("theta0 = 0", "theta0 = 45"), RESULTS / "fd_sec43_5pt.png",
              contour_step=steps5 * 2 // 5)  # fmt: skip
    emit(f"Figures: `fd_sec43_9pt.png`, `fd_sec43_5pt.png` (final psi at t = {t_end:g} for "
         f"theta0 = 0 and 45, and the psi = 0.5 contours at t = {0.4 * t_end:g}, the 45-degree "
         "one turned back by 45 degrees onto the 0-degree one); "
         "`fd_heat_readings.png` (both heat readings at t = 0.4 t_end and t_end).")  # fmt: skip
    emit()

    # -- 3. refinement --------------------------------------------------------------------------
    t_ref = 0.2 / shorten
    emit(f"## 3. Grid refinement of the tip distance at t = {t_ref:g}")
    emit()
    sizes = [n for n in (200, 300, 450, 600, 900) if n <= args.max_n]
    emit(f"dt scaled with dx^2 (steps = ceil({2000 // shorten} (n / 300)^2) for 9 points, "
         f"ceil({2500 // shorten} (n / 300)^2) for 5 points, dt = t / steps, at most 0.9 x the "
         "heat limit with the latent heat's feedback); seed radius 0.1. "
         "Richardson from the three finest grids: f = f0 + C dx^p.")  # fmt: skip
    emit()
    emit("| Laplacian | seed | theta0 | " + " | ".join(f"n = {n}" for n in sizes)
         + " | Richardson limit | observed order | finest vs limit |")  # fmt: skip
    emit("|---|---|---|" + "---|" * len(sizes) + "---|---|---|")
    seeds = (("sharp", 0.0), ("tanh", math.sqrt(2) * KobayashiParams().eps_bar))
    cases = [(9, 2000, seeds[0]), (5, 2500, seeds[0]), (9, 2000, seeds[1])]
    summary = {}
    for lap, base_steps, (seed_name, width) in cases:
        tips_by_theta = {}
        for th in (0, 45):
            params = KobayashiParams(theta0=math.radians(th))
            tips, hs = [], []
            for n in sizes:
                # dt scaled with dx^2, but never above 0.9 x the feedback-aware heat limit
                # (at n = 200 the scaled dt 2.25e-4 is over it)
                limit = fd.stable_dt(params, LENGTH / n, lap)["dt_max"]
                steps = max(math.ceil(base_steps * (n / 300) ** 2 / shorten),
                            math.ceil(t_ref / (0.9 * limit)))
                dt = t_ref / steps
                run = run_case(f"ref_l{lap}_{seed_name}_th{th}_n{n}", params, n, dt, steps, lap,
                               steps, cache, seed_width=width)  # fmt: skip
                tips.append(float(run["tip_distance"][-1]))
                hs.append(LENGTH / n)
                csv_rows.append(f"refine_{seed_name},{th},{lap},{n},{dt:.6g},{steps},{t_ref:g},"
                                f"{tips[-1]:.6f},{run['solid_fraction'][-1]:.6f}")  # fmt: skip
            tips_by_theta[th] = np.array(tips)
            limit, order = richardson(hs, tips) if len(tips) >= 3 else (math.nan, math.nan)
            gap = (tips[-1] - limit) / limit if np.isfinite(limit) else math.nan
            summary[(lap, seed_name, th)] = (tips, limit, order)
            emit(f"| {lap}-point | {seed_name} | {th} | " + " | ".join(f"{t:.4f}" for t in tips)
                 + f" | {limit:.4f} | {order:.2f} | {gap:+.2%} |")  # fmt: skip
        rel = (tips_by_theta[45] - tips_by_theta[0]) / tips_by_theta[0]
        emit(f"| {lap}-point | {seed_name} | (45 - 0) / 0 | "
             + " | ".join(f"{r:+.2%}" for r in rel) + " | | | |")  # fmt: skip
    emit()
    emit(
        "tanh seed: psi0 = (1 - tanh((r - 0.1) / (2 sqrt(2) eps_bar))) / 2, the Allen-Cahn "
        "profile, which samples the same disc on every grid (the sharp seed's cell-sampled "
        "disc changes with dx at first order and differs between axes and diagonals)."
    )
    emit()
    if (9, "tanh", 0) in summary and 300 in sizes and len(sizes) >= 3:
        i300 = sizes.index(300)
        tips0, limit0, order0 = summary[(9, "tanh", 0)]
        tips45, limit45, order45 = summary[(9, "tanh", 45)]
        sharp0 = summary[(9, "sharp", 0)]
        sharp45 = summary[(9, "sharp", 45)]
        emit(
            f"Reading: with the tanh seed both orientations converge at the expected second "
            f"order (observed {order0:.2f} and {order45:.2f}) to one limit, {limit0:.4f} and "
            f"{limit45:.4f} (they must agree: the continuous problem is rotation invariant "
            f"before the walls matter), and the 45 - 0 difference falls from n = 300 on. At the "
            f"paper's n = 300 the tip at t = {t_ref:g} is {sharp0[0][i300]:.4f} (sharp seed, "
            f"theta0 = 0), {(sharp0[0][i300] - limit0) / limit0:+.1%} from that limit: dx = 0.02 "
            f"is not converged, and a 1% orientation difference at n = 300 is within its "
            f"discretization error. The sharp seed converges erratically (observed orders "
            f"{sharp0[2]:.2f} and {sharp45[2]:.2f}, limits {sharp0[1]:.4f} and "
            f"{sharp45[1]:.4f}): its cell-sampled disc is a first-order, orientation-dependent "
            f"initial error, so its Richardson numbers are not an asymptotic estimate."
        )
        emit()

    text = "\n".join(lines) + "\n"
    (RESULTS / "fd_study.md").write_text(text)
    (RESULTS / "fd_study.csv").write_text("\n".join(csv_rows) + "\n")
    print(text)


if __name__ == "__main__":
    main()
