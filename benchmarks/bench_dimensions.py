"""3D against 2D, per interpolant family (issue 29, item 7): ``python -m sphpf.bench``'s
per-size workers on lattice particles in the unit cube (``--geometry box``) and the unit
square at the same particle counts, each size in its own process (its peak memory): build
microseconds per particle, neighbours per particle, bytes per particle of the rows and at
the peak, and the heat step by the folded Laplacian (``matrix``: scene ``heat``'s step, the
one both dimensions have) in nanoseconds per particle. Then the largest cube of lattice
particles the memory guard admits on this machine, found by bisection on the particles per
side through :func:`sphpf.runner.validate`. Writes ``benchmarks/results/bench_dimensions.md``:

    python benchmarks/bench_dimensions.py [--sizes 1e4 1e5] [--families mls_s4 ...]
        [--large mls_s4:1e6 ...]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

from sphpf import ConfigError

RESULTS = Path(__file__).parent / "results"
FAMILIES = ("sph_gauss", "sph_cubic", "sph_wendland", "rbf_ge", "rbf_imq", "rbf_phs", "mls_s3",
            "mls_s4")
SLOW_BUILDS = ("rbf_ge", "rbf_imq", "rbf_phs")  # dense local solves: 1e4 only by default


def worker(size: str, geometry: str, family: str) -> dict:
    command = [sys.executable, "-m", "sphpf.bench", "--worker", size, "--kinds", "matrix",
               "--kernel", family, "--repeats", "3", "--no-spectrum", "--geometry", geometry]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        return {"error": done.stderr.strip().splitlines()[-1]}
    return json.loads(done.stdout.strip().splitlines()[-1])


def row(family: str, size: str, geometry: str, m: dict) -> str:
    if "error" in m:
        return f"| {family} | {size} | {geometry} | failed: {m['error']} |||||||"
    step = m["matrix"]
    return (f"| {family} | {size} | {geometry} | {m['particles']:,} | "
            f"{m['neighbours_per_particle']:.1f} | "
            f"{1e6 * m['build_seconds_per_centre']:.1f} | "
            f"{m['interpolant_bytes_per_particle']:.0f} | "
            f"{m['peak_bytes_per_particle'] / 1024:.1f} | "
            f"{1e9 * step['seconds_per_step'] / step['size']:.1f} |")


def largest_admitted_cube(family: str = "mls_s4") -> tuple[int, str]:
    """The most lattice particles per side of the unit cube (scene heat) that
    :func:`sphpf.runner.validate` admits, and the refusal one more per side meets."""
    from hydra import compose, initialize_config_dir

    import sphpf.run as entry
    from sphpf.runner import validate

    def admitted(n: int) -> str:
        overrides = ["scene=heat", "geometry=box", "particles=lattice", f"kernel={family}",
                     f"particles.spacing={1.0 / (n - 1)!r}"]
        with initialize_config_dir(config_dir=str(entry.CONF_DIR), version_base="1.3"):
            config = entry.to_config(compose(config_name="config", overrides=overrides))
        try:
            validate(config)
        except ConfigError as refusal:
            return str(refusal)
        return ""

    low, high = 10, 1000  # admitted, refused
    if admitted(high) == "":
        return high, "(1000 per side admitted; not searched further)"
    while high - low > 1:
        middle = (low + high) // 2
        low, high = (middle, high) if admitted(middle) == "" else (low, middle)
    return low, admitted(high)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", nargs="+", default=["1e4", "1e5"])
    parser.add_argument("--families", nargs="+", default=list(FAMILIES))
    parser.add_argument("--large", nargs="*", default=["mls_s4:1e6", "sph_wendland:1e6"],
                        help="family:size pairs run in the cube only")
    args = parser.parse_args()
    lines = ["# 3D against 2D: rows, build, memory and the heat step per particle", "",
             f"`python benchmarks/bench_dimensions.py --sizes {' '.join(args.sizes)} "
             f"--families {' '.join(args.families)} --large {' '.join(args.large)}`: "
             f"lattice particles in the unit cube (box) and square, mirror ghosts, each "
             f"family's default support; one process per size, this machine "
             f"({os.cpu_count()} cores, Numba threads: {os.environ.get('NUMBA_NUM_THREADS', 'all')}"
             f"; scipy's matrix step is one thread). `rows B`: the pair, weight and ghost "
             f"arrays per particle; `peak KiB`: the process's peak resident memory per "
             f"particle (a ~300 MB base of imports included, so small sizes read high); "
             f"`step ns`: one `T += dt L T` per particle.", "",
             "| family | size | geometry | particles | neighbours / particle | build us / "
             "particle | rows B / particle | peak KiB / particle | step ns / particle |",
             "|---|---|---|---|---|---|---|---|---|"]
    runs = [(family, size) for family in args.families for size in args.sizes
            if family not in SLOW_BUILDS or float(size) <= 1e4]
    for family, size in runs:
        for geometry in ("square", "box"):
            lines.append(row(family, size, geometry, worker(size, geometry, family)))
            print(lines[-1], flush=True)
    for pair in args.large:
        family, size = pair.split(":")
        lines.append(row(family, size, "box", worker(size, "box", family)))
        print(lines[-1], flush=True)
    per_side, refusal = largest_admitted_cube()
    lines += ["", f"The memory guard admits the unit cube with MLS-S4 up to {per_side} lattice "
              f"particles per side ({per_side**3:,} particles) on this machine now "
              f"(MemAvailable decides); one more per side: {refusal}", ""]
    skipped = [f for f in args.families if f in SLOW_BUILDS]
    if skipped and any(float(s) > 1e4 for s in args.sizes):
        lines.append(f"{', '.join(skipped)} ran at 1e4 only: their dense local solves in 3D "
                     f"(65-80 neighbours, double-double where ill-conditioned) take minutes "
                     f"per 1e4 particles on this machine.")
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "bench_dimensions.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
