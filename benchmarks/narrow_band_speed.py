"""Issue 9's speed benchmark: the full-domain run at 0.02 (``narrow_band=off``) against the
narrow band at the same resolution (band 0.02, ``narrow_band=dendrite``) on domain particles
2x coarser (the default job) and 3x coarser, whole runs from the command line, the
discretization cache off.

    python benchmarks/narrow_band_speed.py OUT_DIR [--repeats 4] [--t-end 0.2]

First each case runs once with an empty Numba cache of its own (compilation included), then
``--repeats`` times with that cache warm, the cases alternating (the machine is shared:
alternation puts the same load on each). Compilation is the first run's wall time minus the
best warm one. Writes ``narrow_band_speed.md`` and ``narrow_band_speed.json`` into OUT_DIR:
per case the best warm wall time (process start to exit; the median beside it), the scene's
own seconds, the loop's seconds and steps, the full run's wall and loop times over the
band's, and for each band case the loop's time per step against the band's active nodes
(from the records' ``elapsed`` and ``band_particles``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sphpf.io import load  # noqa: E402

BAND = ["narrow_band=dendrite", "narrow_band.spacing=0.02"]
FULL = "full 0.02 (narrow_band=off)"
CASES = {
    FULL: ["narrow_band=off"],
    "band 0.02 on domain 0.04 (default job)": [*BAND, "particles.spacing=0.04"],
    "band 0.02 on domain 0.06": [*BAND, "particles.spacing=0.06"],
}


def run_case(overrides: list[str], out: Path, numba_cache: str, t_end: float) -> dict:
    """One whole run as a user starts it; its wall time and the result's own timings."""
    env = {**os.environ, "NUMBA_CACHE_DIR": numba_cache}
    command = [sys.executable, "-m", "sphpf.run", f"hydra.run.dir={out}", "cache.enabled=false",
               f"t_end={t_end}", *overrides]
    start = time.perf_counter()
    subprocess.run(command, env=env, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    ds = load(out / "result.nc")
    row = {"wall_s": wall, "scene_s": float(ds.attrs["wall_seconds"]),
           "loop_s": float(ds.attrs["loop_seconds"]), "steps": int(ds.attrs["steps"]),
           "tip": float(ds.tip_distance[-1]), "solid_fraction": float(ds.solid_fraction[-1])}
    if "band_particles" in ds:
        elapsed, steps = ds.elapsed.values, ds.step.values
        per_step = np.diff(elapsed) / np.maximum(np.diff(steps), 1)
        nodes = ds.band_particles.values[1:]
        picks = np.linspace(0, len(per_step) - 1, 6).round().astype(int)
        row["per_step"] = [{"band_particles": int(nodes[k]), "ms_per_step":
                            float(1e3 * per_step[k])} for k in picks]
        row["band_particles_max"] = int(ds.band_particles.max())
    return row


def main(out: Path, repeats: int, t_end: float) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    caches = {name: tempfile.mkdtemp(prefix="numba_") for name in CASES}
    cold = {name: run_case(overrides, out / f"cold_{k}", caches[name], t_end)
            for k, (name, overrides) in enumerate(CASES.items())}
    warm: dict[str, list[dict]] = {name: [] for name in CASES}
    for repeat in range(repeats):
        for k, (name, overrides) in enumerate(CASES.items()):
            warm[name].append(run_case(overrides, out / f"warm_{k}_{repeat}", caches[name],
                                       t_end))
    summary = {}
    for name in CASES:
        runs = warm[name]
        fastest = min(runs, key=lambda r: r["wall_s"])
        # the best of the repeats: the code's own time, the least disturbed by other work
        best = {key: min(r[key] for r in runs) for key in ("wall_s", "scene_s", "loop_s")}
        summary[name] = {**best, "steps": runs[0]["steps"], "tip": runs[0]["tip"],
                         "solid_fraction": runs[0]["solid_fraction"],
                         "median_wall_s": statistics.median(r["wall_s"] for r in runs),
                         "compile_s": cold[name]["wall_s"] - best["wall_s"],
                         "walls_s": [r["wall_s"] for r in runs],
                         **({"per_step": fastest["per_step"],
                             "band_particles_max": fastest["band_particles_max"]}
                            if "per_step" in fastest else {})}
    full = summary[FULL]
    lines = ["# Narrow band speed (benchmarks/narrow_band_speed.py)", "",
             f"Whole runs from the command line (`python -m sphpf.run ... cache.enabled=false "
             f"t_end={t_end:g}`), Numba cache warm, the best of {repeats} alternating runs "
             "(median wall beside it); compilation = the first run (empty Numba cache) minus "
             "that best. Band: "
             f"`{' '.join(BAND)}` and the domain spacing. {os.cpu_count()} cores, "
             f"load {os.getloadavg()[0]:.2f} at the end.", "",
             "| case | wall (s) | median wall (s) | scene (s) | loop (s) | steps | "
             "speed-up: wall / loop | compile (s) | tip | solid fraction |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for name, row in summary.items():
        row["speedup"] = full["wall_s"] / row["wall_s"]
        row["loop_speedup"] = full["loop_s"] / row["loop_s"]
        lines.append(f"| {name} | {row['wall_s']:.1f} | {row['median_wall_s']:.1f} | "
                     f"{row['scene_s']:.1f} | {row['loop_s']:.1f} | {row['steps']} | "
                     f"{row['speedup']:.2f}x / {row['loop_speedup']:.2f}x | "
                     f"{row['compile_s']:.1f} | {row['tip']:.4f} | "
                     f"{row['solid_fraction']:.4f} |")
    lines += ["", "Warm wall times of each run: " + "; ".join(
        f"{name}: {', '.join(f'{w:.1f}' for w in row['walls_s'])} s"
        for name, row in summary.items()), ""]
    for name, row in summary.items():
        if "per_step" not in row:
            continue
        lines += [f"## {name}: time per step against active band nodes", "",
                  "| band nodes | ms / step |", "|---|---|"]
        lines += [f"| {p['band_particles']} | {p['ms_per_step']:.2f} |" for p in row["per_step"]]
        lines.append("")
    lines.append(f"Full run: {full['loop_s'] / full['steps'] * 1e3:.2f} ms a step on average.")
    path = out / "narrow_band_speed.md"
    path.write_text("\n".join(lines) + "\n")
    (out / "narrow_band_speed.json").write_text(json.dumps(summary, indent=1))
    print(path)
    return path


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--repeats", type=int, default=4)
    parser.add_argument("--t-end", type=float, default=0.2)
    arguments = parser.parse_args()
    main(arguments.out, arguments.repeats, arguments.t_end)
