"""Cost and agreement of the forward-Euler stability check (issue 10, item 3).

For each case's folded Laplacian (``disc.ops.folded_laplacian()``) compares the ARPACK check
used before (12 largest-magnitude and 12 rightmost eigenvalues converged to ``tol = 1e-8``,
kept here as :func:`arpack_reference`) with :func:`sphpf.stability.forward_euler_report`:
dt_max, max Re(lambda), the growing flag and the seconds each takes. Writes
``benchmarks/results/stability_check.md``. Run single-threaded:

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/stability_check.py \
        [--matrix-dir DIR] [--old-cache FILE] [--cases NAME ...]

``--matrix-dir`` keeps the built matrices (``stab_<case>.npz``, outside the repository);
``--old-cache`` keeps the reference results (JSON), whose run takes tens of minutes.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np
import scipy
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from sphpf.stability import forward_euler_report

RESULTS = Path(__file__).parent / "results"
LATTICE = ("geometry=square", "particles=lattice", "particles.spacing=0.02")
CASES = {  # name: (what, overrides of the default job: disk, mesh particles, RBF-GE gamma 0.01)
    "disk_rbf_ge_002": ("default job: disk, mesh 0.02, RBF-GE", ("particles.spacing=0.02",)),
    "lattice_sph_cubic_002": ("[0,6]^2 lattice 0.02, SPH cubic", (*LATTICE, "kernel=sph_cubic")),
    "lattice_mls_s4_002": ("[0,6]^2 lattice 0.02, MLS-S4", (*LATTICE, "kernel=mls_s4")),
    "lattice_rbf_ge_002": ("[0,6]^2 lattice 0.02, RBF-GE", (*LATTICE, "kernel=rbf_ge")),
    "disk_rbf_ge_004_nospread": ("growing: disk, mesh 0.04, RBF-GE, kernel.max_spread=null",
                                 ("particles.spacing=0.04", "kernel.max_spread=null")),
    "disk_random_mls_s4_003": ("growing: disk, uniform random 0.03, MLS-S4",
                               ("particles=random", "particles.jitter=null",
                                "particles.spacing=0.03", "kernel=mls_s4")),
}


def arpack_reference(matrix: sp.csr_matrix, growth_tolerance: float = 1e-9) -> dict:
    """The check as it was before the fast path (sphpf.stability at 6c62865)."""
    n = matrix.shape[0]
    largest = spla.eigs(matrix, k=12, which="LM", return_eigenvectors=False, tol=1e-8)
    rightmost = spla.eigs(matrix, k=12, which="LR", return_eigenvectors=False, tol=1e-8,
                          ncv=60, maxiter=20 * n)
    eig = np.concatenate([largest, rightmost])
    radius = float(np.max(np.abs(eig)))
    decaying = eig[eig.real < -growth_tolerance * radius]
    return {"dt_max": float(np.min(-2.0 * decaying.real / np.abs(decaying) ** 2)),
            "max_real": float(eig.real.max()), "radius": radius,
            "growing": bool(eig.real.max() > growth_tolerance * radius)}


def folded_laplacian(overrides) -> sp.csr_matrix:
    """The case's operator, through the library (Hydra composition as ``sphpf.run``)."""
    from hydra import compose, initialize_config_dir

    import sphpf.run as entry
    from sphpf.discretization.build import discretize

    with initialize_config_dir(config_dir=str(entry.CONF_DIR), version_base="1.3"):
        config = entry.to_config(compose(config_name="config", overrides=list(overrides)))
    return sp.csr_matrix(discretize(config).ops.folded_laplacian())


def load_or_build(name: str, matrix_dir: Path | None, overrides=None) -> sp.csr_matrix:
    """Case ``name``'s operator (``overrides``: its own, default ``CASES[name]``'s), kept in
    ``matrix_dir`` as ``stab_<name>.npz`` when given."""
    path = None if matrix_dir is None else matrix_dir / f"stab_{name}.npz"
    if path is not None and path.exists():
        return sp.load_npz(path).tocsr()
    matrix = folded_laplacian(CASES[name][1] if overrides is None else overrides)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        sp.save_npz(path, matrix)
    return matrix


def timed(function, *args):
    wall, cpu = time.perf_counter(), time.process_time()
    out = function(*args)
    return out, time.perf_counter() - wall, time.process_time() - cpu


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--matrix-dir", type=Path, default=None)
    parser.add_argument("--old-cache", type=Path, default=None)
    parser.add_argument("--cases", nargs="*", default=list(CASES))
    args = parser.parse_args()
    cache = json.loads(args.old_cache.read_text()) if args.old_cache and \
        args.old_cache.exists() else {}
    load = [os.getloadavg()[0]]
    rows = []
    for name in args.cases:
        matrix = load_or_build(name, args.matrix_dir)
        if name not in cache:
            old, wall, cpu = timed(arpack_reference, matrix)
            cache[name] = {**old, "seconds": wall, "cpu_seconds": cpu}
            if args.old_cache:
                args.old_cache.write_text(json.dumps(cache, indent=1))
        old = cache[name]
        runs = [timed(forward_euler_report, matrix) for _ in range(3)]  # best of 3: noisy host
        new, wall, cpu = min(runs, key=lambda run: run[1])
        rows.append((name, matrix.shape[0], old, new, wall, cpu))
        print(f"{name}: n = {matrix.shape[0]}, old {old['dt_max']:.6g} {old['max_real']:.4g} "
              f"{old['growing']} {old['seconds']:.1f} s; new {new.dt_max:.6g} "
              f"{new.max_real:.4g} {new.growing} {wall:.2f} s", flush=True)
        load.append(os.getloadavg()[0])
    write_report(rows, load)


def write_report(rows, load):
    threads = {key: os.environ.get(key, "unset")
               for key in ("NUMBA_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    lines = [
        "# Stability check: ARPACK to convergence (old) vs the fast path (new)",
        "",
        "`python benchmarks/stability_check.py`. Old: 12 largest-magnitude + 12 rightmost "
        "eigenvalues at tol 1e-8 (ncv 60). New: `sphpf.stability.forward_euler_report` "
        "(4 largest-magnitude Ritz values at tol 1e-2; rightmost screen of M + rho I at "
        "tol 1e-4 rho in float32; a growing mode refined to 1e-8 in float64). New time: "
        "best of 3.",
        "",
        f"Threads: {', '.join(f'{k}={v}' for k, v in threads.items())}; "
        f"{os.cpu_count()} cores shared with other jobs (1-minute load average "
        f"{min(load):.1f}-{max(load):.1f} during the run, so absolute times are inflated; "
        f"old and new ran back to back on each case). Python {platform.python_version()}, "
        f"scipy {scipy.__version__}.",
        "",
        "| case | n | dt_max old | dt_max new | new/old - 1 | max Re old | max Re new | "
        "growing old | growing new | s old | s new | CPU s old | CPU s new | speed-up |",
        "|---|---:|---:|---:|---:|---:|---:|---|---|---:|---:|---:|---:|---:|",
    ]
    for name, n, old, new, wall, cpu in rows:
        lines.append(
            f"| {CASES[name][0]} | {n} | {old['dt_max']:.6g} | {new.dt_max:.6g} | "
            f"{new.dt_max / old['dt_max'] - 1:+.2%} | {old['max_real']:.4g} | "
            f"{new.max_real:.4g} | {old['growing']} | {new.growing} | {old['seconds']:.1f} | "
            f"{wall:.2f} | {old.get('cpu_seconds', float('nan')):.1f} | {cpu:.2f} | "
            f"{old['seconds'] / wall:.0f}x |")
    lines += ["", "max Re of a stable operator is its constant mode (lambda ~ 0, to rounding; "
              "the float32 screen reports a value within 1e-5 rho above 0 as 0)."]
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "stability_check.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
