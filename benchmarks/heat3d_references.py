"""The 3D heat equation against references (issue 29), every particle run through the
``heat`` scene's own discretization (:func:`sphpf.discretization.build.discretize`) and
forward Euler (:func:`sphpf.solvers.linear.forward_euler`):

1. the box ``[0, 1]^3``: the mode ``cos(pi x) cos(pi y) cos(pi z)`` (rate ``3 pi^2``) on the
   7-point FD baseline (:mod:`sphpf.solvers.fd_heat3d`, 16 / 32 / 64 cells a side) and on
   lattice particles (MLS-S4, mirror ghosts);
2. the ball of radius 1: ``j0(k r)``, ``k = 4.4934`` (rate ``k^2``), mesh particles at 0.1,
   mirror ghosts, MLS-S4 and RBF-GE (gamma 0.01);
3. ``box_with_sphere_hole`` (``[-1, 1]^3``, cavity of radius 0.25 at the centre), which has
   no exact mode: the box's mode as the initial field, its projection on that mode at
   ``t = 4 / (3 pi^2)`` against the 7-point FD reference with the cavity as a staircase of
   solid cells (32 / 64 / 96 cells a side at a quarter of its bound, Richardson-extrapolated
   at first order).

Each amplitude is ``A(t) = sum V T phi / sum V phi^2`` (V: particle or cell volumes) over
``A(0)``; particles step at ``dt = auto`` (0.9 of the bound, as a run does) and at a tenth of
the bound (forward Euler's own error, ``~ rate dt / 2``, then below 0.2 %, so what remains is
the space error). Writes ``benchmarks/results/heat3d_references.md``:

    python benchmarks/heat3d_references.py
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_dir

import sphpf.run as entry
from sphpf.discretization.build import discretize
from sphpf.runner import validate
from sphpf.scenes import heat
from sphpf.solvers import linear
from sphpf.solvers.fd_heat3d import cell_centres, seven_point_laplacian

RESULTS = Path(__file__).parent / "results"


def config_of(*overrides):
    with initialize_config_dir(config_dir=str(entry.CONF_DIR), version_base="1.3"):
        return validate(entry.to_config(compose(config_name="config", overrides=[
            "scene=heat", "cache.enabled=false", *overrides])))


def amplitude(operator, T0, phi, volume, t_end, dt):
    frames, steps = linear.forward_euler(operator, T0, dt, np.array([0.0, t_end]), 10**9)
    weight = volume * phi
    return float(frames[-1] @ weight / (frames[0] @ weight)), steps


def particle_runs(overrides, initial, t_end=None):
    """``(A(t_end) at dt = auto, at a tenth of the bound, particles, t_end, seconds)``; the
    amplitudes are None where the operator has modes that grow at any dt (the scene refuses
    to run it), and the third item is then the largest real part of its spectrum."""
    start = time.perf_counter()
    config = config_of(*overrides)
    disc = discretize(config)
    operator = disc.ops.folded_laplacian()
    report = disc.spectrum()
    x, volume = disc.particles.x, disc.particles.volume
    if report.growing:
        return None, None, report.max_real, t_end, time.perf_counter() - start
    phi, rate = initial(x)
    t_end = 1.0 / rate if t_end is None else t_end
    auto = amplitude(operator, phi, phi, volume, t_end, 0.9 * report.dt_max)[0]
    fine = amplitude(operator, phi, phi, volume, t_end, 0.1 * report.dt_max)[0]
    return auto, fine, len(x), t_end, time.perf_counter() - start


def box_mode(lower, length):
    def initial(x):
        return np.prod(np.cos(np.pi * (x - lower) / length), axis=1), 3 * np.pi**2 / length**2
    return initial


def sphere_mode(x):
    k = heat.SPHERICAL_J1_ZERO
    return np.sinc(k * np.linalg.norm(x, axis=1) / np.pi), k**2


def fd_run(cells, lower, upper, initial, t_end, hole_radius=0.0, fraction=0.1):
    x, dx = cell_centres(lower, upper, cells)
    fluid = np.linalg.norm(x - 0.5 * (lower + upper), axis=1) > hole_radius
    operator = seven_point_laplacian(cells, dx, fluid)
    phi, _ = initial(x[fluid])
    # forward Euler's bound for the 7-point operator is dx^2 / 6; ``fraction`` of it keeps
    # its time error (~ rate dt / 2) below the space error
    return amplitude(operator, phi, phi, np.full(len(phi), dx**3), t_end,
                     fraction * dx**2 / 6)[0]


def main() -> None:
    lines = ["# 3D heat against references", "", "`python benchmarks/heat3d_references.py` "
             "(A: the projection on the initial mode at t_end over A(0); exact: exp(-rate t))",
             ""]
    # 1. box
    t_box = 1.0 / (3 * np.pi**2)
    exact = np.exp(-1.0)
    lines += ["## Box [0, 1]^3, mode cos cos cos, t = 1 / (3 pi^2)", "",
              "| method | resolution | A(t) / exact - 1 (dt auto) | same, dt = bound / 10 |",
              "|---|---|---|---|"]
    for cells in (16, 32, 64):
        a = fd_run(cells, np.zeros(3), np.ones(3), box_mode(np.zeros(3), 1.0), t_box)
        lines.append(f"| FD 7-point | {cells}^3 cells | | {a / exact - 1:.3e} |")
        print(lines[-1], flush=True)
    for spacing in (1 / 16, 1 / 32):
        auto, fine, n, _, sec = particle_runs(["geometry=box", "particles=lattice",
                                               f"particles.spacing={spacing}",
                                               "kernel=mls_s4"], box_mode(np.zeros(3), 1.0))
        lines.append(f"| MLS-S4, lattice, mirror | {n} particles | {auto / exact - 1:.3e} | "
                     f"{fine / exact - 1:.3e} |")
        print(lines[-1], flush=True)
    # 2. sphere
    lines += ["", "## Ball of radius 1, j0(k r), k R = 4.4934, t = 1 / k^2", "",
              "| method | particles | A(t) / exact - 1 (dt auto) | same, dt = bound / 10 | "
              "seconds |", "|---|---|---|---|---|"]
    for kernel in ("mls_s4", "rbf_ge"):
        auto, fine, n, _, sec = particle_runs(["geometry=sphere", "particles=mesh",
                                               "particles.spacing=0.1", f"kernel={kernel}"],
                                              sphere_mode)
        lines.append(f"| {kernel}, mesh 0.1, mirror | {n} | {auto / exact - 1:.3e} | "
                     f"{fine / exact - 1:.3e} | {sec:.0f} |")
        print(lines[-1], flush=True)
    # 3. box with a spherical cavity
    lower, upper = -np.ones(3), np.ones(3)
    initial = box_mode(lower, 2.0)
    t_hole = 4.0 / (3 * np.pi**2)
    lines += ["", "## box_with_sphere_hole ([-1, 1]^3, cavity radius 0.25), the box mode, "
              "t = 4 / (3 pi^2)", "", "| method | resolution | A(t) | A(t) / FD limit - 1 "
              "(dt auto) | same, dt = bound / 10 |", "|---|---|---|---|---|"]
    # a quarter of the bound there: time error ~ rate dt / 2 < 1e-4 at 64 cells and finer
    fd = {cells: fd_run(cells, lower, upper, initial, t_hole, 0.25, fraction=0.25)
          for cells in (32, 64, 96)}
    limit = 3 * fd[96] - 2 * fd[64]  # the staircase is first order in dx: (96 A - 64 A') / 32
    for cells, a in fd.items():
        lines.append(f"| FD 7-point, staircase cavity | {cells}^3 cells | {a:.6f} | | "
                     f"{a / limit - 1:.3e} |")
        print(lines[-1], flush=True)
    lines.append(f"| FD limit (Richardson, first order) | | {limit:.6f} | | |")
    lines.append(f"| (the box without the cavity: exp(-1)) | | {exact:.6f} | | |")
    for kernel in ("mls_s4", "rbf_ge"):
        auto, fine, n, _, sec = particle_runs(
            ["geometry=box_with_sphere_hole", "particles=mesh", "particles.spacing=0.1",
             f"kernel={kernel}", "scene.initial=random"], initial, t_hole)
        if auto is None:  # the scene refuses this operator: say so instead of a number
            lines.append(f"| {kernel}, mesh 0.1, mirror | | modes grow at any dt (max Re "
                         f"lambda = {n:.3g}, refitted rows included) | | |")
        else:
            lines.append(f"| {kernel}, mesh 0.1, mirror | {n} particles | {fine:.6f} | "
                         f"{auto / limit - 1:.3e} | {fine / limit - 1:.3e} |")
        print(lines[-1], flush=True)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "heat3d_references.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
