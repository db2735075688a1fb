"""The 3D grid anisotropy of the FD baseline (issue 30, item 5, its FD part): the effective eps4
of an equilibrium crystal on the 7- and 19-point grids at dx = 0.8 W0, at input eps4 = 0 (the
spurious anisotropy), 0.0171, and 0.0171 turned 30 degrees about z.

The run. A crystal in a closed box reaches the Wulff shape of its surface energy a(n) (KR1c):
U uniform at its Gibbs-Thomson value, no growth. It is stable in a box small enough that
solidifying raises U faster than the sphere's equilibrium U rises with its radius (volume
V < pi R^4 / (4 d0) for the octant of a sphere of radius R). A sphere of R0 = 16 W0 at the
corner of the octant [0, 32]^3 (V = 32768 < 93000 W0^3 at D = 1, d0 = 0.554 W0), U0 = -2 d0 /
R0 (the sphere's equilibrium, so that the crystal keeps its size and only its shape relaxes),
Karma-Rappel with W0 = tau0 = 1, D = 1 (lambda = 1.60), explicit Euler at 0.9 of the bound, to
t = 1600 tau0 (the l = 4 shape mode relaxes in about 50 tau0; the table gives the drift of
eps4 from t = 1200). The turned crystal sits at the centre of the half box [-32, 32]^2 x
[0, 32] (z = 0 stays a mirror plane of a crystal turned about z; the x and y walls are 16 W0
from it in a uniform U). A finer 19-point run (dx = 0.4 W0) gives the continuum limit the
estimator reads at this crystal size (the diffuse interface's own shift of the radii).

The estimator (:func:`sphpf.crystal_shape.effective_eps4`): the phi = 0 radii along <100>,
<110>, <111>, fitted to the Wulff radii R (1 + eps4), R (1 - eps4), R (1 - 5 eps4 / 3).
Writes ``benchmarks/results/fd3d_anisotropy.md`` and ``.csv`` (6.3 minutes on one core of
this shared 2-core machine at load 4, 9.4 at load 5; the dx = 0.4 run is two thirds of it):

    NUMBA_NUM_THREADS=1 python benchmarks/fd3d_anisotropy.py
"""

from __future__ import annotations

import csv
import math
import time
from pathlib import Path

import numpy as np

from sphpf import crystal_shape
from sphpf.models.karma_rappel import KarmaRappelParams
from sphpf.solvers import fd3d

RESULTS = Path(__file__).parent / "results"
R0, LENGTH, D = 16.0, 32.0, 1.0
T_END, T_CHECK = 1600.0, 1200.0
DT_SAFETY = 0.9
INPUT_EPS4 = 0.0171
# (Laplacian, input eps4, rotation about z in degrees, dx)
CASES = [(7, 0.0, 0.0, 0.8), (19, 0.0, 0.0, 0.8),
         (7, INPUT_EPS4, 0.0, 0.8), (19, INPUT_EPS4, 0.0, 0.8),
         (7, INPUT_EPS4, 30.0, 0.8), (19, INPUT_EPS4, 30.0, 0.8),
         (19, INPUT_EPS4, 0.0, 0.4)]


def grid_of(rotation_degrees: float, dx: float) -> fd3d.Grid3:
    """The octant, or the half box for a turned crystal."""
    n = int(round(LENGTH / dx))
    if rotation_degrees == 0.0:
        return fd3d.Grid3(n, n, n, dx)
    return fd3d.Grid3(2 * n, 2 * n, n, dx, (-LENGTH, -LENGTH, 0.0))


def equilibrate(laplacian: int, eps4: float, rotation_degrees: float, dx: float) -> dict:
    """The crystal's fit at T_CHECK and T_END, the run's steps, cells and seconds."""
    capillary = KarmaRappelParams(eps4=eps4, diffusivity=D).capillary_length
    U0 = -2.0 * capillary / R0
    params = KarmaRappelParams(eps4=eps4, diffusivity=D, undercooling=U0,
                               theta0=math.radians(rotation_degrees))
    grid = grid_of(rotation_degrees, dx)
    rotation = fd3d.crystal_rotation(params.theta0)
    r = np.linalg.norm(grid.centres(), axis=1)
    phi0 = np.tanh((R0 - r) / (math.sqrt(2.0) * params.W0)).reshape(grid.shape)
    state = fd3d.new_state(phi0, np.full(grid.shape, U0))
    unit = fd3d.ones_like(state)
    dt = DT_SAFETY * fd3d.stable_dt(params, dx, laplacian)["dt_max"]
    start, fits = time.perf_counter(), {}
    for t_fit in (T_CHECK, T_END):
        while state.step * dt < t_fit:
            fd3d.step(state, params, dx, dt, laplacian, rotation, unit)
        fits[t_fit] = crystal_shape.effective_eps4(state.psi_interior, grid.origin, dx,
                                                   rotation=rotation)
    return {"laplacian": laplacian, "input_eps4": eps4, "rotation": rotation_degrees,
            "dx": dx, "eps4": fits[T_END]["eps4"],
            "drift": fits[T_END]["eps4"] - fits[T_CHECK]["eps4"], "R": fits[T_END]["R"],
            "r100": fits[T_END]["r100"], "r110": fits[T_END]["r110"],
            "r111": fits[T_END]["r111"], "U_spread": float(np.ptp(state.T_interior)),
            "cells": grid.nx * grid.ny * grid.nz, "steps": state.step, "dt": dt,
            "seconds": time.perf_counter() - start}


def relative(row: dict) -> str:
    return f"{row['eps4'] / row['input_eps4'] - 1:+.2%}" if row["input_eps4"] else ""


def table(rows: list[dict]) -> str:
    reference = next(r for r in rows if r["dx"] == 0.4)
    lines = [
        "# 3D grid anisotropy of the FD baseline (Karma-Rappel, equilibrium crystal)", "",
        "`NUMBA_NUM_THREADS=1 python benchmarks/fd3d_anisotropy.py`: a crystal of R = 16 W0 "
        "relaxed to its equilibrium (Wulff) shape in a closed box to t = 1600 tau0 (D = 1, "
        "U0 = -2 d0 / R0); effective eps4 from the phi = 0 radii along <100>, <110>, <111> "
        "(`sphpf.crystal_shape.effective_eps4`). drift: eps4(1600) - eps4(1200).", "",
        "| Laplacian | dx / W0 | input eps4 | turned about z | effective eps4 | effective / "
        "input - 1 | against the dx = 0.4 19-point run | drift | R / W0 | cells | steps | "
        "seconds |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        against = f"{r['eps4'] / reference['eps4'] - 1:+.2%}" if r["input_eps4"] else ""
        lines.append(
            f"| {r['laplacian']}-point | {r['dx']:g} | {r['input_eps4']:g} | "
            f"{r['rotation']:g} deg | {r['eps4']:.6f} | {relative(r)} | {against} | "
            f"{r['drift']:+.1e} | {r['R']:.3f} | {r['cells']} | {r['steps']} | "
            f"{r['seconds']:.0f} |")
    coarse = next(r for r in rows if r["laplacian"] == 19 and r["dx"] == 0.8
                  and r["input_eps4"] and r["rotation"] == 0.0)
    limit = reference["eps4"] + (reference["eps4"] - coarse["eps4"]) / 3.0  # dx^2: 0.8, 0.4
    lines += ["", f"The 19-point runs at dx = 0.8 and 0.4 extrapolated at second order (the "
              f"continuum's effective eps4 for this crystal, the estimator's own bias): "
              f"{limit:.6f} ({limit / INPUT_EPS4 - 1:+.2%} of the input)."]
    lines += ["", "Known values (issue 30): a 7-point Laplacian makes an input 0.0171 act as "
              "about 0.0136 (-21 %); a 19-point one loses about 3 %.", ""]
    return "\n".join(lines)


def main() -> None:
    rows = []
    for case in CASES:
        rows.append(equilibrate(*case))
        r = rows[-1]
        print(f"{r['laplacian']:>2}-point dx {r['dx']:g} eps4 {r['input_eps4']:g} "
              f"turned {r['rotation']:g}: effective {r['eps4']:.6f} {relative(r)} "
              f"(drift {r['drift']:+.1e}, {r['seconds']:.0f} s)", flush=True)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "fd3d_anisotropy.md").write_text(table(rows))
    with open(RESULTS / "fd3d_anisotropy.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


if __name__ == "__main__":
    main()
