"""A fresh clone's first default job (issue 31): total and compile seconds, two commits side by
side.

    python benchmarks/first_run.py OUT_DIR [--before REF] [--after REF] [--repeats 2]

Each run clones the repository afresh (``git clone`` copies no ``__pycache__``, so Numba's
cache is empty, as is the discretization cache under the clone's ``outputs/``) and runs
``python -m sphpf.run`` there with this interpreter, its ``PYTHONPATH`` the clone; the two
commits alternate (the machine is shared: alternation puts the same load on each) and the
load average is read before each run. Total: process start to exit. Compile: the result's
``compile_seconds`` where the commit records it. Writes ``first_run.md`` and
``first_run.json`` into OUT_DIR.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import xarray as xr

REPO = Path(__file__).resolve().parents[1]


def one_run(ref: str, scratch: Path, index: int) -> dict:
    clone = scratch / f"clone_{index}"
    subprocess.run(["git", "clone", "-q", str(REPO), str(clone)], check=True)
    subprocess.run(["git", "-C", str(clone), "checkout", "-q", ref], check=True)
    load = os.getloadavg()[0]
    out = scratch / f"out_{index}"
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "sphpf.run", f"hydra.run.dir={out}"], cwd=clone,
                   env={**os.environ, "PYTHONPATH": str(clone)}, check=True,
                   capture_output=True)
    total = time.perf_counter() - start
    with xr.open_dataset(out / "result.nc") as ds:
        attrs = ds.attrs
        tip = float(ds.tip_distance.sel(t=0.2, method="nearest"))
        row = {"ref": ref, "load": load, "total": total, "tip": tip,
               **{key: float(attrs[key]) for key in ("wall_seconds", "build_seconds",
                                                      "loop_seconds", "compile_seconds")
                  if key in attrs}}
    subprocess.run(["rm", "-rf", str(clone), str(out)], check=True)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--before", default="HEAD~1")
    parser.add_argument("--after", default="HEAD")
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    refs = [subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", ref], check=True,
                           capture_output=True, text=True).stdout.strip()
            for ref in (args.before, args.after)]
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        for _ in range(args.repeats):
            for ref in refs:
                rows.append(one_run(ref, Path(scratch), len(rows)))
                print(rows[-1], flush=True)
    (args.out / "first_run.json").write_text(json.dumps(rows, indent=1))
    lines = ["| commit | load (1 min) | total s | compile s | build s | loop s | tip(0.2) |",
             "|---|---|---|---|---|---|---|"]
    for row in rows:
        compile_s = f"{row['compile_seconds']:.1f}" if "compile_seconds" in row else "-"
        lines.append(f"| {row['ref']} | {row['load']:.1f} | {row['total']:.1f} | {compile_s} | "
                     f"{row['build_seconds']:.1f} | {row['loop_seconds']:.1f} | "
                     f"{row['tip']!r} |")
    (args.out / "first_run.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
