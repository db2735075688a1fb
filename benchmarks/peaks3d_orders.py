"""Peaks in 3D on the cubic lattice, n = 21 / 41 / 61 per side (issue 29): the relative
errors (Eq. 95) of the gradient and of the corrected Laplacian of ``sphpf.exact.peaks3d``
over the inner cube ``|x_k| <= 2`` of ``[-3, 3]^3``, for MLS-S4, RBF-GE (gamma 0.01, and
gamma 0.1 beside it) and the SPH kernels, and the observed orders between successive n
(``log(e_1 / e_2) / log(h_1 / h_2)``) and over all three (least squares of log e on log h).

Every number is one run of the ``peaks`` scene through :func:`sphpf.runner.validate` and
the scene's ``run`` (the same code as ``python -m sphpf.run scene=peaks geometry=box``).
Writes ``benchmarks/results/peaks3d_orders.md``:

    python benchmarks/peaks3d_orders.py [--sizes 21 41 61] [--families mls_s4 ...]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_dir

import sphpf.run as entry
from sphpf.runner import validate
from sphpf.scenes import SCENES

RESULTS = Path(__file__).parent / "results"
CASES = {  # label: overrides
    "MLS-S4": ["kernel=mls_s4"],
    "RBF-GE gamma 0.01": ["kernel=rbf_ge", "gamma=0.01"],
    "RBF-GE gamma 0.1": ["kernel=rbf_ge", "gamma=0.1"],
    "SPH-W": ["kernel=sph_wendland"],
    "SPH-S3": ["kernel=sph_cubic"],
    "SPH-GE": ["kernel=sph_gauss"],
}


def measure(overrides: list[str], n: int) -> dict:
    overrides = ["scene=peaks", "geometry=box", "particles=lattice", f"particles.n={n}",
                 "cache.enabled=false", *overrides]
    with initialize_config_dir(config_dir=str(entry.CONF_DIR), version_base="1.3"):
        config = validate(entry.to_config(compose(config_name="config", overrides=overrides)))
    start = time.perf_counter()
    ds = SCENES["peaks"].run(config)
    return {"gradient": float(ds.rel_error_gradient), "laplacian": float(ds.rel_error_laplacian),
            "f": float(ds.rel_error_f), "seconds": time.perf_counter() - start,
            "neighbours": float(ds.mean_neighbors), "condition": float(ds.max_condition)}


def orders(spacings: np.ndarray, errors: np.ndarray) -> tuple[list[float], float]:
    pairwise = [float(np.log(errors[k] / errors[k + 1]) / np.log(spacings[k] / spacings[k + 1]))
                for k in range(len(errors) - 1)]
    return pairwise, float(np.polyfit(np.log(spacings), np.log(errors), 1)[0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[21, 41, 61])
    parser.add_argument("--families", nargs="+", default=list(CASES))
    args = parser.parse_args()
    spacings = 6.0 / (np.array(args.sizes) - 1.0)
    lines = ["# Peaks in 3D: gradient and Laplacian orders on the cubic lattice", "",
             "`python benchmarks/peaks3d_orders.py` (errors over the inner cube |x_k| <= 2 "
             "of [-3, 3]^3; h = the family's default support in spacings).", "",
             "| family | n | gradient error | Laplacian error | f error | mean neighbours | "
             "max condition | seconds |", "|---|---|---|---|---|---|---|---|"]
    summary = ["", "| family | gradient orders (pairwise) | gradient order (fit) | "
               "Laplacian orders (pairwise) | Laplacian order (fit) |", "|---|---|---|---|---|"]
    for label in args.families:
        rows = [measure(CASES[label], n) for n in args.sizes]
        for n, row in zip(args.sizes, rows, strict=True):
            lines.append(f"| {label} | {n} | {row['gradient']:.4g} | {row['laplacian']:.4g} | "
                         f"{row['f']:.4g} | {row['neighbours']:.1f} | {row['condition']:.3g} | "
                         f"{row['seconds']:.1f} |")
            print(lines[-1], flush=True)
        grad_pair, grad_fit = orders(spacings, np.array([r["gradient"] for r in rows]))
        lap_pair, lap_fit = orders(spacings, np.array([r["laplacian"] for r in rows]))
        summary.append(f"| {label} | {', '.join(f'{o:.2f}' for o in grad_pair)} | "
                       f"{grad_fit:.2f} | {', '.join(f'{o:.2f}' for o in lap_pair)} | "
                       f"{lap_fit:.2f} |")
        print(summary[-1], flush=True)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "peaks3d_orders.md").write_text("\n".join(lines + summary) + "\n")


if __name__ == "__main__":
    main()
