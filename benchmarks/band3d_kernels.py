"""The 3D band's kernels against an earlier commit's, in one process on one state (issue 30's
speed criterion): the coefficients (KR1c), the phi update (KR3) and U's substep on the band
(KR4), each of ``--base`` (default e7690f6, the node-at-a-time sums over all 81 offsets)
and of the checkout (the half stencil's pairs; U's substep over a run's nodes innermost),
timed alternately (best of ``--rounds`` rounds of 10 calls, one thread recommended), with
the largest differences of their outputs.

    NUMBA_NUM_THREADS=1 python benchmarks/band3d_kernels.py [--radius 5 --length 16]

The state is :mod:`sphpf.bench.band`'s octant case after 20 steps. Prints a Markdown table
and the load average before and after; ``--out`` writes it too. ``sys.path`` takes the
checkout's root.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sphpf.bench.band import band_case, composed  # noqa: E402
from sphpf.scenes.kr_steady_tip3d import problem  # noqa: E402
from sphpf.solvers import band3d as new  # noqa: E402
from sphpf.steppers import build  # noqa: E402


def base_module(commit: str, folder: Path):
    """``sphpf/solvers/band3d.py`` of ``commit`` as a module of its own name."""
    source = subprocess.run(["git", "-C", str(ROOT), "show", f"{commit}:sphpf/solvers/band3d.py"],
                            capture_output=True, text=True, check=True).stdout
    path = folder / f"band3d_{commit}.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[path.stem] = module
    spec.loader.exec_module(module)
    return module


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--base", default="e7690f6")
    parser.add_argument("--active", type=float, default=3380, help="about this many active nodes")
    parser.add_argument("--rounds", type=int, default=12)
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    load_before = os.getloadavg()
    stepper = build(config := composed(*band_case(int(args.active), 3)[0]), problem(config), True)
    for _ in range(20):
        stepper.advance()
    s = stepper.solver
    p, h = s.params, s.half
    n = len(s.active)
    with tempfile.TemporaryDirectory() as folder:
        old = base_module(args.base, Path(folder))
        coef = {"base": np.zeros((len(s.psi), 4)), "this": np.zeros((len(s.psi), 4))}
        phi = {k: np.zeros(n) for k in coef}
        dphi = {k: np.zeros(n) for k in coef}
        U = {k: np.zeros(n) for k in coef}
        source = np.linspace(0.0, 1e-3, n)
        full = (s.offsets, s.dNdx, s.dNdy, s.dNdz)
        pairs = (h.offsets, h.dNdx, h.dNdy, h.dNdz)
        kernels = {
            ("coefficients", "base"): lambda: old.band_coefficients3d(
                s.psi, s.coefficient, *full, s.walls, p.eps4, p.W0, s.rotation, coef["base"]),
            ("coefficients", "this"): lambda: new.band_coefficients3d(
                s.psi, s.coefficient, *pairs, s.walls, p.eps4, p.W0, s.rotation, coef["this"]),
            ("phi update", "base"): lambda: old.band_advance3d(
                s.psi, s.T_band, s.active, *full, s.lap, coef["base"], s.dt_psi, p.tau0, p.W0,
                p.coupling, phi["base"], dphi["base"]),
            ("phi update", "this"): lambda: new.band_advance3d(
                s.psi, s.T_band, s.active, *pairs, h.laplacian, coef["this"], s.dt_psi, p.tau0,
                p.W0, p.coupling, phi["this"], dphi["this"]),
            ("U substep", "base"): lambda: old.fine_heat_advance(
                s.U_fine, s.active, s.offsets, s.lap, 0.01, 1.0, source, 0.25, U["base"]),
            ("U substep", "this"): lambda: new.fine_heat_advance3d(
                s.U_fine, s.active, s.active_runs, h.offsets, h.laplacian, 0.01, 1.0, source,
                0.25, U["this"]),
        }
        for kernel in kernels.values():
            kernel()
        best = dict.fromkeys(kernels, np.inf)
        for _ in range(args.rounds):
            for key, kernel in kernels.items():
                start = time.perf_counter()
                for _ in range(10):
                    kernel()
                best[key] = min(best[key], (time.perf_counter() - start) / 10)
    nodes = {"coefficients": len(s.coefficient), "phi update": n, "U substep": n}
    ids = s.coefficient
    diffs = {"coefficients": np.abs(coef["this"][ids] - coef["base"][ids]).max()
             / np.abs(coef["base"][ids]).max(),
             "phi update": np.abs(phi["this"] - phi["base"]).max(),
             "U substep": np.abs(U["this"] - U["base"]).max()}
    lines = [f"3D band kernels, {args.base} against this checkout: {n:,} active nodes, "
             f"{len(ids):,} coefficient nodes, {os.environ.get('NUMBA_NUM_THREADS', 'all')} "
             f"thread(s), load {load_before[0]:.2f} before, {os.getloadavg()[0]:.2f} after.",
             "", "| kernel | ns / node, base | ns / node, this | speed-up | largest difference |",
             "|---|---|---|---|---|"]
    for name, count in nodes.items():
        b, t = best[name, "base"], best[name, "this"]
        lines.append(f"| {name} | {1e9 * b / count:.0f} | {1e9 * t / count:.0f} | "
                     f"{b / t:.2f} | {diffs[name]:.2g} |")
    phi_b = best["coefficients", "base"] + best["phi update", "base"]
    phi_t = best["coefficients", "this"] + best["phi update", "this"]
    with_U_b = phi_b + s.fine_substeps * best["U substep", "base"]
    with_U_t = phi_t + s.fine_substeps * best["U substep", "this"]
    lines += ["", f"phi substep (coefficients and update): {n / phi_b:.3g} against "
              f"{n / phi_t:.3g} node updates per second, {phi_b / phi_t:.2f} times; with "
              f"its {s.fine_substeps} U substeps: {n / with_U_b:.3g} against "
              f"{n / with_U_t:.3g}, {with_U_b / with_U_t:.2f} times."]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        Path(args.out).write_text(text)


if __name__ == "__main__":
    main()
