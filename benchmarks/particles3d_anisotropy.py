"""The anisotropy of the Karma-Rappel model on 3D particles and on the 3D band (issue 30,
item 5, its particle and band parts): the effective eps4 of an equilibrium crystal on the
octant's lattice particles (MLS-S4, mirror ghosts, :mod:`sphpf.solvers.sph_pfm3d`) at spacing
0.8 W0, or on the narrow band's nodes at 0.8 W0 over heat particles at 1.6 W0
(``narrow_band=fine_heat``, :mod:`sphpf.steppers.band3d`), at input eps4 = 0.0171 and at 0
(the spurious anisotropy), beside the 7- and 19-point grids of the same crystal, run to the
same times.

The run is :mod:`benchmarks.fd3d_anisotropy`'s: a sphere of R0 at the corner of the octant
[0, L]^3, U0 = -2 d0 / R0 (its equilibrium), D = 1, W0 = tau0 = 1, explicit Euler at 0.9 of
each method's bound, the fit at ``t_check`` and ``t_end`` (their difference: the drift). The
particles go through the scene's own stepper (``scene=kr_steady_tip geometry=octant
solver=sph_pfm``, the config composed as ``python -m sphpf.run`` composes it).

The estimator (:func:`sphpf.crystal_shape.effective_eps4`) reads a cell-centred grid; the
lattice's nodes sit on the mirror planes (x_i = i s), so the nodes' field is mirrored across
them first (each plane's node once): the whole crystal on cells centred at -(n - 1) s ...
(n - 1) s, its centre at the origin.

    NUMBA_NUM_THREADS=1 python benchmarks/particles3d_anisotropy.py [R0 L t_check t_end [keys]]

(defaults 16 32 300 400: the FD benchmark's crystal, a quarter of its run; the particles'
step is ~100x the grid's per point, so its 1600 tau0 would take about half an hour a case on
one core; ``keys``: overrides of the particles' runs, e.g. ``kernel.h=3.5`` or
``solver.stencil=plain``, the particles' runs alone with them; with ``model.theta0=30`` the
crystal turned about z, input eps4 alone, at the centre of the cube [-L, L]^3: no mirror
planes through it but z = 0, and the box has no half-height variant). With
``narrow_band=fine_heat`` among the keys the band runs instead of the particles (phi on band
nodes at 0.8 W0, U on domain particles at 1.6 W0 and on the band's nodes), the grids beside
it always (turned with it on the same cube). Writes
``benchmarks/results/<particles|band>3d_anisotropy_R<R0>[_L<L>][_<keys>].md`` and ``.csv``;
the node-steps per second are phi's updates (every particle each step, or the band's active
nodes each phi step) over the stepping's seconds.

The scene's own checks refuse a turned crystal and the box (``model.theta0`` 0 and
``geometry=octant`` only: its tip probes read the octant's x axis, a [100] axis only then);
the steppers take both, and the script builds the stepper without them, as for the
particles: the band's lattice takes any box with axis-plane walls (mirror index maps) and
turns (KR1c)'s flux by ``model.theta0`` as the particles do.

Measured with the default stencil (``solver.stencil=auto``: isotropic_lap4, the gradient
rows exact on the harmonic cubics, the Laplacian on all quartics,
:mod:`sphpf.discretization.moments3d`), R0 = 16 to t = 400, load 9-11 on this 2-core
machine (68921 particles, 16 and 9 minutes a case): effective eps4 0.016992 at input 0.0171
(-0.63 %, drift from t = 300 +5.2e-5), spurious -0.000247 at 0 (drift -2.9e-7; the target,
below 1e-4, is missed: a sixth of the plain stencil's, 2.4 times the 19-point grid's).
``solver.stencil=isotropic`` (load 0.4-1.5, 6.4 and 3.3 minutes a case): -1.53 %, spurious
-0.000189. MLS-S4's own weights (``solver.stencil=plain``, before the correction existed,
load 5, 4.5 and 4.8 minutes a case): 0.018497 (+8.2 %, drift +5.5e-5), spurious 0.001385:
with eps4 = 0 only the Laplacian weights act on phi, so the spurious part is the lattice
Laplacian's own (its O(s^2) error is not direction-free, as the 7-point one's is not, of
the opposite sign). The grids at the same times: 0.013576 (7-point, -20.6 %) and 0.016648
(19-point, -2.6 %), within 0.03 points of their t = 1600 values in ``fd3d_anisotropy.md``.

The stencils on the small crystal (8 16 200 300, 9261 particles, 0.5-1.5 minutes a case at
load 5-10), effective at 0.0171 and spurious at 0: plain +6.66 % and +0.00122; isotropic
(both operators exact on the harmonic polynomials) -2.84 %, -0.00027; fourth (on all cubics
and quartics) -4.09 %, -0.00033; isotropic_lap4 -1.61 %, -0.00033; isotropic at
``kernel.h=3.5`` -5.44 %; the 19-point grid -3.80 %, -0.00016 (its 0.4 W0 run 0.016934, the
two extrapolated at second order 0.017095: the estimator's continuum value at R0 = 8 is the
input's too). At this resolution the interface's profile reaches k s ~ 1.5, where a
correction at small k no longer sets the symbols: the gradient's fourth-order rows fall
below the isotropic ones there (the effective eps4 falls with them, -2.4 points), the
Laplacian's fourth-order rows raise it (+1.2 points); the best of the four pairs is the
default. Turned 30 deg about z (R0 = 8 in the cube [-16, 16]^3, 68921 particles, 11 minutes
at load 9): 0.017262 (+0.95 %), 2.6 % above the same crystal unturned; the 19-point grid
turns from 0.016450 to 0.016605 (+0.9 %) on the same crystal, the 7-point one from 0.013361
to 0.015176 (+13.6 %). At R0 = 16 (``16 24 300 400 solver.stencil=isotropic_lap4
model.theta0=30``, the cube [-24, 24]^3, 226981 particles: the 32 W0 cube's 531441 would
take 2 hours a case here): 0.017225 (+0.73 %), +1.44 % against the 24 W0 octant's unturned
0.016980 (-0.70 %, spurious -0.000249; the 19-point grid turns by +0.54 % at R0 = 16).
MLS-S4's earlier survey of the spurious eps4 (R0 = 8, t = 300, plain): kernel.h 2.0 / 2.5 /
2.75 / 3.0 / 3.5: -0.0037 / +0.0012 / +0.00055 / -0.00029 / -0.00010; RBF-PHS -0.00038, SPH
Wendland -0.00062. With ``kernel.h=3.5`` (plain) the R0 = 16 crystal: effective 0.016684
(-2.43 %, drift +5.1e-5), spurious -0.000044. The node-to-cell mirroring reads an analytic
crystal (:func:`sphpf.crystal_shape.wulff_like_phi`, R = 8 on the 0.8 lattice) as eps4 =
-5e-7 at 0 and 0.017093 at 0.0171 (turned 30 deg, on the cube's nodes: 1e-6 and 0.017099).

The numbers above were measured while a mirror ghost took the MLS interpolant's value at
its mirror point. Since a mirror ghost takes its mirror particle's own value
(:func:`sphpf.boundary.walls.mirror_rows`) and the lattice's volumes are the trapezoid
weights (load 2-3.5): isotropic_lap4 R0 = 8: 0.017109 (+0.05 %), spurious -0.000139;
isotropic -1.17 %, -0.000082; fourth -2.46 %, -0.000139; plain +8.42 %, +0.001422; R0 = 16:
0.017105 (+0.03 %), -0.000163; in the 24 W0 octant 0.017093 (-0.04 %), -0.000165; turned
30 deg in the cube [-24, 24]^3 0.017225 as before (no mirror near it): +0.77 % against the
24 W0 octant. A box other than 2 R0 is in the results' names (``_L24``).

The band (``16 24 300 400 narrow_band=fine_heat narrow_band.stencil=isotropic_lap4``, the
particles' default pair of rows on the band's one stencil; load 2.5-4.6 on this 2-core
machine, a 2-thread production run beside it): effective 0.017093 (-0.04 %, drift
+6.5e-5), spurious -0.000165, the particles' numbers in the same 24 W0 octant to 1e-7
(17,384 active band nodes, no rebuild, 4,096 heat particles; 54 s and 40 s a case against
the particles' 107 s and 87 s). Turned 30 deg (``... model.theta0=30``, the cube [-24,
24]^3): 0.017226 (+0.73 %), +0.77 % against its unturned partner (130,336 active nodes,
29,791 heat particles, 5.5 minutes against the particles' 13.4). The grids beside it, the
same times: 7-point 0.013549 (-20.8 %), spurious -0.002848, turned 0.015388 (+13.6 %
against unturned); 19-point 0.016623 (-2.8 %), -0.000101, turned 0.016729 (+0.64 %).

The spurious -0.000165 is the band Laplacian's lattice anisotropy (at eps4 = 0 the gradient
rows do not act), the planar fronts' energy varying with direction: predicted without
stepping as -0.000170 (7-point -0.00290, 19-point -0.000080;
``benchmarks/band3d_front_anisotropy.py``), falling as s^4. With the band's
``narrow_band.stencil=isotropic_lap4_sextic`` (the Laplacian's sixth moments made
direction-free too, the fronts' anisotropy -0.000032, as s^6; load 10-14): effective
0.017257 (+0.92 %, drift +6.6e-5), spurious -0.000021 (89 s and 41 s a case); turned 30
deg 0.017304 (+0.27 % against unturned, 2057 s at load 14-24); the grids beside it, turned
and not, gave the same digits as before.
"""

from __future__ import annotations

import csv
import math
import sys
import time
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_dir

import sphpf.run as entry
from sphpf import crystal_shape
from sphpf.models.karma_rappel import KarmaRappelParams
from sphpf.scenes.kr_steady_tip3d import problem
from sphpf.solvers import fd3d
from sphpf.steppers import build

RESULTS = Path(__file__).parent / "results"
D, DX, DT_SAFETY = 1.0, 0.8, 0.9
INPUT_EPS4 = 0.0171
# the band's U: on the domain particles of HEAT_OVER_BAND band spacings (the scene's null,
# heat particles at 1.6 W0 under band nodes at 0.8), and on the band's nodes (fine_heat)
HEAT_OVER_BAND = 2


def method_of(keys: tuple[str, ...]) -> str:
    """``band`` when the overrides turn the narrow band on (``narrow_band=fine_heat``, or
    ``on``), else ``particles`` (every particle stepped)."""
    groups = [k.split("=", 1)[1] for k in keys if k.startswith("narrow_band=")]
    return "band" if groups and groups[-1] != "off" else "particles"


def cases_of(method: str, keys: tuple[str, ...]) -> list[tuple[str, float]]:
    """(method, input eps4) to run: the lattice method at 0.0171 and 0 (a turned crystal:
    0.0171 alone), beside it the 7- and 19-point grids of the same crystal at the same
    times: always beside the band (they cost less than it), beside the particles only in
    their run without overrides (as their committed results were made)."""
    inputs = [INPUT_EPS4] if turned_degrees(keys) != 0.0 else [INPUT_EPS4, 0.0]
    grids = method == "band" or not keys
    return [(m, e) for m in (method, *(("fd7", "fd19") if grids else ())) for e in inputs]


def equilibrium_undercooling(eps4: float, R0: float) -> float:
    return -2.0 * KarmaRappelParams(eps4=eps4, diffusivity=D).capillary_length / R0


def mirrored(phi_nodes: np.ndarray) -> np.ndarray:
    """The nodes' field ``[k, j, i]`` at ``(i, j, k) s`` mirrored across the three planes at
    the origin (each plane's nodes once)."""
    for axis in range(3):
        flipped = np.flip(np.take(phi_nodes, range(1, phi_nodes.shape[axis]), axis=axis), axis)
        phi_nodes = np.concatenate([flipped, phi_nodes], axis=axis)
    return phi_nodes


def lattice_nodes(stepper, method: str, lower: float) -> np.ndarray:
    """phi on the lattice's nodes ``lower + (i, j, k) s`` as ``[k, j, i]``: the particles'
    own values (placed by their keys), or the band's key grid without its wall ghosts
    (a node the band has left keeps its last value: far from the interface, where the
    estimator clips phi anyway)."""
    if method == "band":
        lattice, pad = stepper.lattice, stepper.lattice.pad
        cx, cy, cz = lattice.cells
        grid = stepper.solver.psi.reshape(lattice.shape)
        return grid[pad:pad + cz + 1, pad:pad + cy + 1, pad:pad + cx + 1].copy()
    x, phi = stepper.x, stepper.solver.psi[:stepper.n]
    index = np.round((x - lower) / DX).astype(int)
    n = index.max(axis=0) + 1
    nodes = np.full(n[::-1], np.nan)
    nodes[index[:, 2], index[:, 1], index[:, 0]] = phi
    return nodes


def octant_fit(nodes: np.ndarray) -> dict:
    """The estimator on the octant's nodes ``x = (i, j, k) s``: the nodes sit on the mirror
    planes, so the whole crystal is their field mirrored (module docstring)."""
    full = mirrored(nodes)
    n = np.array(nodes.shape[::-1])
    origin = -(n - 0.5) * DX  # cell i' of the mirrored grid centred at (i' - (n - 1)) s
    return crystal_shape.effective_eps4(full, origin, DX)


def turned_degrees(keys: tuple[str, ...]) -> float:
    """The crystal's turn about z in the overrides (``model.theta0=30``), degrees."""
    values = [float(k.split("=", 1)[1]) for k in keys if k.startswith("model.theta0=")]
    return values[-1] if values else 0.0


def box_fit(nodes: np.ndarray, length: float, degrees: float) -> dict:
    """The estimator on the cube [-L, L]^3's nodes ``-L + (i, j, k) s`` (the crystal turned
    ``degrees`` about z at its centre): a whole grid, no mirroring."""
    rotation = fd3d.crystal_rotation(math.radians(degrees))
    return crystal_shape.effective_eps4(nodes, np.full(3, -length - 0.5 * DX), DX,
                                        rotation=rotation)


def run_lattice(method: str, eps4: float, R0: float, length: float, times,
                keys: tuple[str, ...] = ()) -> tuple[list, dict]:
    """``method``: ``particles`` (every lattice particle at 0.8 W0 stepped) or ``band``
    (phi on band nodes at 0.8 W0, U on domain particles at 1.6 W0 and on the band:
    :mod:`sphpf.steppers.band3d`); ``keys``: overrides of their keys (the default: MLS-S4,
    the scene's; the band's ``narrow_band=...`` among them). A crystal turned about z
    (``model.theta0``) has no mirror planes x = 0 and y = 0: it sits at the centre of the
    cube [-L, L]^3 (8 octants' nodes). The scene's own checks (octant, theta0 = 0: the tip
    probes read the octant's axis) are not run here, as the steppers need neither."""
    degrees = turned_degrees(keys)
    where = ["geometry=octant", f"geometry.length={length:g}"] if degrees == 0.0 else \
        ["geometry=box", f"geometry.length={2 * length:g}",
         f"geometry.origin=[{-length:g},{-length:g},{-length:g}]"]
    spacing = ["narrow_band=off", f"particles.spacing={DX:g}"] if method == "particles" else \
        [f"narrow_band.spacing={DX:g}", f"particles.spacing={HEAT_OVER_BAND * DX:g}"]
    overrides = ["scene=kr_steady_tip", *where,
                 f"scene.radius={R0:g}", "solver=sph_pfm", "particles=lattice", "kernel=mls_s4",
                 *spacing, f"model.eps4={eps4:g}", f"model.diffusivity={D:g}",
                 f"model.undercooling={equilibrium_undercooling(eps4, R0)!r}",
                 f"scene.dt_safety={DT_SAFETY:g}", "cache.enabled=false", *keys]
    with initialize_config_dir(config_dir=str(entry.CONF_DIR), version_base="1.3"):
        config = entry.to_config(compose(config_name="config", overrides=overrides))
    stepper = build(config, problem(config), method == "band")
    lower = 0.0 if degrees == 0.0 else -length
    fits, stepping, node_steps = [], 0.0, 0
    for t_fit in times:
        clock = time.perf_counter()
        while stepper.t < t_fit - 1e-9:
            stepper.advance()
            # phi's updates: every particle a step, or the band's active nodes a phi step
            node_steps += stepper.n if method == "particles" else \
                len(stepper.solver.active) * stepper.solver.substeps
        stepping += time.perf_counter() - clock
        nodes = lattice_nodes(stepper, method, lower)
        fits.append(octant_fit(nodes) if degrees == 0.0 else box_fit(nodes, length, degrees))
    if method == "band":  # phi's steps and the band's size at the end; the heat particles
        solver = stepper.solver
        counts = {"points": len(solver.active), "steps": stepper.steps * solver.substeps,
                  "dt": solver.dt_psi, "heat_particles": stepper.n,
                  "rebuilds": len(stepper.rebuild_log["step"])}
    else:
        counts = {"points": stepper.n, "steps": stepper.steps, "dt": stepper.dt,
                  "heat_particles": stepper.n, "rebuilds": 0}
    return fits, {**counts, "rate": node_steps / stepping}


def run_grid(laplacian: int, eps4: float, R0: float, length: float, times,
             degrees: float = 0.0) -> tuple[list, dict]:
    """The grid of cells of 0.8 W0 over the octant [0, L]^3 (its walls mirror planes), or
    for a crystal turned ``degrees`` about z over the cube [-L, L]^3, as the lattice's."""
    params = KarmaRappelParams(eps4=eps4, diffusivity=D, theta0=math.radians(degrees),
                               undercooling=equilibrium_undercooling(eps4, R0))
    n = int(round(length / DX))
    grid = fd3d.Grid3(n, n, n, DX) if degrees == 0.0 else \
        fd3d.Grid3(2 * n, 2 * n, 2 * n, DX, (-length, -length, -length))
    phi0 = np.tanh((R0 - np.linalg.norm(grid.centres(), axis=1)) / math.sqrt(2.0))
    state = fd3d.new_state(phi0.reshape(grid.shape), np.full(grid.shape, params.undercooling))
    unit, rotation = fd3d.ones_like(state), fd3d.crystal_rotation(params.theta0)
    dt = DT_SAFETY * fd3d.stable_dt(params, DX, laplacian)["dt_max"]
    fits = []
    for t_fit in times:
        while state.step * dt < t_fit:
            fd3d.step(state, params, DX, dt, laplacian, rotation, unit)
        fits.append(crystal_shape.effective_eps4(state.psi_interior, grid.origin, DX,
                                                 rotation=rotation))
    return fits, {"points": grid.nx * grid.ny * grid.nz, "steps": state.step, "dt": dt,
                  "heat_particles": 0, "rebuilds": 0, "rate": math.nan}


def measure(method: str, eps4: float, R0: float, length: float, times,
            keys: tuple[str, ...] = ()) -> dict:
    start = time.perf_counter()
    if method in ("particles", "band"):
        (check, end), counts = run_lattice(method, eps4, R0, length, times, keys)
    else:
        (check, end), counts = run_grid(int(method[2:]), eps4, R0, length, times,
                                        turned_degrees(keys))
    return {"method": method, "input_eps4": eps4, "dx": DX, "eps4": end["eps4"],
            "drift": end["eps4"] - check["eps4"], "R": end["R"], "r100": end["r100"],
            "r110": end["r110"], "r111": end["r111"], **counts,
            "seconds": time.perf_counter() - start}


def relative(row: dict) -> str:
    return f"{row['eps4'] / row['input_eps4'] - 1:+.2%}" if row["input_eps4"] else ""


def table(rows: list[dict], R0: float, length: float, times, load: str,
          keys: tuple[str, ...] = ()) -> str:
    degrees, method = turned_degrees(keys), method_of(keys)
    where = f"the corner of the octant [0, {length:g}]^3" if degrees == 0.0 else \
        f"the centre of the cube [-{length:g}, {length:g}]^3, turned {degrees:g} deg about z"
    lattice = ("lattice particles (MLS-S4, mirror ghosts" if method == "particles" else
               f"phi on the 3D narrow band's nodes at {DX:g} W0, U on domain lattice "
               f"particles at {HEAT_OVER_BAND * DX:g} W0 (and on the band's nodes with "
               "fine_heat; MLS-S4, mirror ghosts")
    grids = any(r["method"].startswith("fd") for r in rows)
    points = ("particles" if method == "particles" else "the band's active nodes at the end "
              "(heat_particles: the domain particles)")
    rate = ("particle-steps / s: particles x steps" if method == "particles" else
            "node-steps / s: the active nodes summed over phi's steps")
    lines = [
        f"# Anisotropy of the Karma-Rappel model on the 3D {method} (equilibrium crystal)", "",
        f"`NUMBA_NUM_THREADS=1 python benchmarks/particles3d_anisotropy.py {R0:g} {length:g} "
        f"{times[0]:g} {times[1]:g}{''.join(' ' + k for k in keys)}`: a crystal of R0 = "
        f"{R0:g} W0 at {where} relaxed towards its Wulff shape to t = {times[1]:g} tau0 (D = "
        f"1, U0 = -2 d0 / R0), {lattice}; the overrides: {' '.join(keys) or 'none'})"
        + (" beside the 7- and 19-point grids" if grids else "")
        + f", phi at 0.8 W0; drift: eps4({times[1]:g}) - eps4({times[0]:g}); points: {points}; "
        f"steps and dt: phi's; {rate} over the stepping's seconds (one Numba thread). "
        f"Load average before and after the runs: {load}.", "",
        "| method | input eps4 | effective eps4 | effective / input - 1 | drift | R / W0 | "
        "points | heat particles | steps | dt | rebuilds | node-steps / s | seconds |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        speed = f"{r['rate']:.3g}" if math.isfinite(r["rate"]) else ""
        lines.append(f"| {r['method']} | {r['input_eps4']:g} | {r['eps4']:.6f} | "
                     f"{relative(r)} | {r['drift']:+.1e} | {r['R']:.3f} | {r['points']} | "
                     f"{r['heat_particles'] or ''} | {r['steps']} | {r['dt']:.4f} | "
                     f"{r['rebuilds']} | {speed} | {r['seconds']:.0f} |")
    return "\n".join(lines + [""])


def load_average() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def main(argv: list[str]) -> None:
    R0, length, t_check, t_end = (float(v) for v in (argv[:4] or ["16", "32", "300", "400"]))
    # overrides of the lattice runs (kernel.h=3.5, solver.stencil=..., narrow_band=fine_heat)
    keys = tuple(argv[4:])
    times, method = (t_check, t_end), method_of(keys)
    rows, load_before = [], load_average()
    for case, eps4 in cases_of(method, keys):
        rows.append(measure(case, eps4, R0, length, times, keys))
        r = rows[-1]
        print(f"{case} eps4 {eps4:g}: effective {r['eps4']:.6f} {relative(r)} (drift "
              f"{r['drift']:+.1e}, {r['points']} points, {r['steps']} steps, "
              f"{r['rate']:.3g} node-steps/s, {r['seconds']:.0f} s)", flush=True)
    load = f"{load_before} / {load_average()}"
    RESULTS.mkdir(exist_ok=True)
    # a box other than the default 2 R0 (the turned crystal's partner) in the name too
    stem = (f"{method}3d_anisotropy_R{R0:g}" + ("" if length == 2 * R0 else f"_L{length:g}")
            + "".join(f"_{k}" for k in keys))
    (RESULTS / f"{stem}.md").write_text(table(rows, R0, length, times, load, keys))
    with open(RESULTS / f"{stem}.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


if __name__ == "__main__":
    main(sys.argv[1:])
