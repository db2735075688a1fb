"""The spectrum check on every interpolant family, with and without the run's horizon.

For each family's folded Laplacian at spacing 0.02 (the [0,6]^2 lattice, 90,601 unknowns, and
the full-domain default job's disk mesh, 82,538) times :func:`sphpf.stability.forward_euler_report`
without a horizon (the growth screen at ``RESOLUTION`` of the spectral radius) and with the
horizon a default dendrite run gives it (``growth_horizon``: t_end 0.2 times the heat
equation's k = 1, so the screen resolves 1 / 0.2). The two alternate in one process, best of
2; dt_max, the growing flag and max Re(lambda) must agree. Writes
``benchmarks/results/spectrum_families.md``:

    python benchmarks/spectrum_families.py [--matrix-dir DIR] [--families NAME ...]

``--matrix-dir`` keeps the built matrices (``stab_<case>.npz``) between runs.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from stability_check import RESULTS, load_or_build

from sphpf.models.kobayashi import KobayashiParams
from sphpf.solvers.sph_pfm import growth_horizon
from sphpf.stability import forward_euler_report

FAMILIES = ("sph_gauss", "sph_cubic", "sph_wendland", "mls_s3", "mls_s4", "rbf_ge", "rbf_imq")
GEOMETRIES = {"lattice": ("geometry=square", "particles=lattice"), "disk": ()}


def best_of(matrix, horizon, rounds: int = 2):
    times, report = [], None
    for _ in range(rounds):
        start = time.perf_counter()
        report = forward_euler_report(matrix, horizon=horizon)
        times.append(time.perf_counter() - start)
    return min(times), report


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--matrix-dir", type=Path, default=None)
    parser.add_argument("--families", nargs="*", default=list(FAMILIES))
    args = parser.parse_args()
    horizon = growth_horizon(KobayashiParams(), 0.2)
    rows, load = [], [os.getloadavg()[0]]
    for family in args.families:
        for geometry, overrides in GEOMETRIES.items():
            name = f"{geometry}_{family}"
            matrix = load_or_build(name, args.matrix_dir, (*overrides, "particles.spacing=0.02",
                                                           "narrow_band=off", f"kernel={family}"))
            (plain, old), (sized, new) = best_of(matrix, None), best_of(matrix, horizon)
            agree = (old.dt_max == new.dt_max and old.growing == new.growing
                     and (not old.growing or old.max_real == new.max_real))
            rows.append((family, geometry, matrix.shape[0], old.spectral_radius,
                         old.resolution, plain, new.resolution, sized, agree))
            print(rows[-1], flush=True)
            load.append(os.getloadavg()[0])
    lines = ["# The spectrum check with the run's horizon", "",
             "`python benchmarks/spectrum_families.py`: `forward_euler_report` without a "
             f"horizon and with a default dendrite run's ({horizon:g}); seconds, best of 2, "
             "alternating in one process. `resolution`: growth rates of the unit Laplacian "
             "below it may go unseen (1 / horizon within 1e-4 and 1e-3 of rho). "
             f"1-minute load average {min(load):.1f}-{max(load):.1f}.", "",
             "| family | operator | n | rho | resolution, no horizon | s | resolution, "
             "horizon | s | ratio | dt_max, growing, max Re agree |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---|"]
    for family, geometry, n, rho, res_old, plain, res_new, sized, agree in rows:
        lines.append(f"| {family} | {geometry} | {n} | {rho:.4g} | {res_old:.3g} | "
                     f"{plain:.2f} | {res_new:.3g} | {sized:.2f} | {sized / plain:.2f} | "
                     f"{agree} |")
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "spectrum_families.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
