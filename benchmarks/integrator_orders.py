"""Observed order in dt of each integrator (``solver.integrator``) on the full-domain run.

The run is ``python -m sphpf.run narrow_band=off``: one seed in the disk, RBF-GE on 82,538
mesh particles at 0.02, to t = 0.2. Explicit Euler at ``dt=auto`` takes 0.9 of the bound in
``N0`` steps; each integrator runs at ``dt = 0.2 / N`` for ``N = N0, 2 N0, 4 N0`` (0.9, 0.45
and 0.225 of the bound, the last step landing on t = 0.2 exactly), and the observed order of
the tip distance and the solid fraction at t = 0.2 is ``log2(|q_1 - q_2| / |q_2 - q_4|)``
(the spatial error cancels in the differences). ``q_4 + (q_4 - q_2) / (2^p - 1)`` is the
dt -> 0 extrapolation, the time error of each run its distance from it. Writes
``benchmarks/results/integrator_orders.md``:

    python benchmarks/integrator_orders.py [--steps N0] [--integrators NAME ...]
                                          [--base KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

from hydra import compose, initialize_config_dir

import sphpf.run as entry
from sphpf.io import load
from sphpf.runner import run

RESULTS = Path(__file__).parent / "results"
T_END = 0.2


def one_run(base: list[str], integrator: str, steps: int) -> dict:
    overrides = [*base, f"solver.integrator={integrator}", f"dt={T_END / steps!r}",
                 f"t_end={T_END}", "output.plot=false", "output.every=100000"]
    with initialize_config_dir(config_dir=str(entry.CONF_DIR), version_base="1.3"):
        config = entry.to_config(compose(config_name="config", overrides=overrides))
    start = time.perf_counter()
    ds = load(run(config, Path(tempfile.mkdtemp(prefix="orders-"))))
    return {"steps": int(ds.attrs["steps"]), "t": float(ds.t[-1]),
            "tip": float(ds.tip_distance[-1]), "solid": float(ds.solid_fraction[-1]),
            "loop": float(ds.attrs["loop_seconds"]), "wall": time.perf_counter() - start}


def orders(runs: list[dict], key: str) -> tuple[float, float]:
    """The observed order of ``key`` and its dt -> 0 extrapolation."""
    q1, q2, q4 = (run[key] for run in runs)
    order = math.log2(abs(q1 - q2) / abs(q2 - q4))
    return order, q4 + (q4 - q2) / (2.0**order - 1.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5564,
                        help="N0: the Euler run's steps at dt=auto (0.9 of the bound)")
    parser.add_argument("--integrators", nargs="+", default=["euler", "ssprk2", "ssprk3"])
    parser.add_argument("--base", nargs="*", default=["narrow_band=off"])
    args = parser.parse_args()
    lines = [f"# Observed order in dt: `{' '.join(args.base)}`, t = {T_END}", "",
             f"dt = {T_END} / N for N = {args.steps}, {2 * args.steps}, {4 * args.steps} "
             "(0.9, 0.45, 0.225 of Euler's bound); one run each, this machine, one process.",
             "", "| integrator | N | tip(0.2) | solid fraction | loop s | tip time error | "
             "solid time error |", "|---|---|---|---|---|---|---|"]
    summary = []
    for integrator in args.integrators:
        runs = [one_run(args.base, integrator, n * args.steps) for n in (1, 2, 4)]
        (p_tip, tip0), (p_solid, solid0) = orders(runs, "tip"), orders(runs, "solid")
        for n, r in zip((1, 2, 4), runs, strict=True):
            lines.append(f"| {integrator} | {n * args.steps} | {r['tip']:.10f} | "
                         f"{r['solid']:.10f} | {r['loop']:.1f} | {r['tip'] / tip0 - 1:+.2e} | "
                         f"{r['solid'] / solid0 - 1:+.2e} |")
        summary.append(f"- {integrator}: observed order {p_tip:.2f} (tip), {p_solid:.2f} "
                       f"(solid fraction); dt -> 0: tip {tip0:.8f}, solid {solid0:.8f}")
        print(lines[-3:], summary[-1], flush=True)
    text = "\n".join([*lines, "", *summary, ""])
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "integrator_orders.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
