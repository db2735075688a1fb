"""Issue 28's rebuild benchmark: the Gauss band's default-job-sized run (``narrow_band=gauss``:
degree 2, 123,408 Gauss points at mean spacing 0.0151) against the lattice band's (the default
job), whole runs from the command line, back to back.

    python benchmarks/gauss_band_rebuild.py [--label after] [--code DIR] [--repeats 2]
        [--out benchmarks/results]

``--code`` runs another checkout's code (its root on PYTHONPATH, e.g. a worktree at the commit
before a change, ``--label before``); NUMBA_NUM_THREADS and the rest of the environment are
passed on as given. A first run of each fills the Numba and discretization caches (a cache of
the benchmark's own); then ``--repeats`` runs of each, the two alternating (the machine is
shared: alternation puts the same load on each). Writes ``gauss_band_rebuild_<label>.json``
into ``--out`` and rewrites ``gauss_band_rebuild.md`` there from every label's JSON found:
per label the Gauss and lattice wall times (process start to exit, best and median) and their
ratio, each run's loop seconds, tip(0.2) with all digits, the Gauss run's rebuilds (count,
seconds, share of the loop), the least-squares fit ``seconds = a + b added + c size`` over
its rebuilds (``added``: stencil rows built, ``size``: active points; from the result's
rebuild log) and its rebuilds binned by band size.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sphpf.io import load  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASES = {"gauss": ["narrow_band=gauss"], "lattice": []}
BINS = 6  # rebuilds binned by band size into this many groups of equal count


def run_case(code: Path, overrides: list[str], out: Path, caches: dict) -> dict:
    """One whole run as a user starts it (``code`` on PYTHONPATH); its wall time and the
    result's timings, tip and rebuild log."""
    env = {**os.environ, "PYTHONPATH": str(code), "NUMBA_CACHE_DIR": caches["numba"]}
    command = [sys.executable, "-m", "sphpf.run", f"hydra.run.dir={out}", "output.plot=false",
               f"cache.dir={caches['discretization']}", *overrides]
    start = time.perf_counter()
    subprocess.run(command, env=env, cwd=code, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    ds = load(out / "result.nc")
    row = {"wall_s": wall, "loop_s": float(ds.attrs["loop_seconds"]),
           "steps": int(ds.attrs["steps"]), "tip": float(ds.tip_distance.values[-1]),
           "load": os.getloadavg()[0]}
    if "rebuild_seconds" in ds:
        row["rebuilds"] = {name: ds[f"rebuild_{name}"].values.tolist()
                           for name in ("step", "added", "size", "seconds")}
        # the rebuilds' seconds in the rows and in the bound (absent before issue 28)
        row["parts"] = {part: float(ds.attrs.get(f"band_rebuild_{part}_seconds", np.nan))
                        for part in ("rows", "bound")}
    return row


def fit(rebuilds: dict) -> dict:
    """``seconds = a + b added + c size`` by least squares, and the same without ``size``."""
    added, size = np.asarray(rebuilds["added"], float), np.asarray(rebuilds["size"], float)
    seconds = np.asarray(rebuilds["seconds"], float)
    full = np.column_stack([np.ones_like(added), added, size])
    (a, b, c), *_ = np.linalg.lstsq(full, seconds, rcond=None)
    residual = seconds - full @ np.array([a, b, c])
    return {"a_ms": 1e3 * a, "b_us_per_added": 1e6 * b, "c_us_per_size": 1e6 * c,
            "rms_ms": 1e3 * float(np.sqrt(np.mean(residual ** 2))),
            "corr_added_size": float(np.corrcoef(added, size)[0, 1])}


def measure(code: Path, label: str, repeats: int, out: Path) -> dict:
    work = Path(tempfile.mkdtemp(prefix="gauss_rebuild_"))
    caches = {"numba": str(work / "numba"), "discretization": str(work / "cache")}
    runs: dict[str, list[dict]] = {name: [] for name in CASES}
    try:
        for name, overrides in CASES.items():  # compile and fill the caches
            run_case(code, overrides, work / f"first_{name}", caches)
        for repeat in range(repeats):
            for name, overrides in CASES.items():
                runs[name].append(run_case(code, overrides, work / f"{name}_{repeat}",
                                           caches))
    finally:
        shutil.rmtree(work, ignore_errors=True)  # the runs' files and caches: scratch
    summary: dict = {"label": label, "code": str(code), "repeats": repeats,
                     "threads": os.environ.get("NUMBA_NUM_THREADS", "all"),
                     "cores": os.cpu_count()}
    for name, rows in runs.items():
        fastest = min(rows, key=lambda r: r["wall_s"])
        summary[name] = {"wall_s": fastest["wall_s"],
                         "median_wall_s": statistics.median(r["wall_s"] for r in rows),
                         "walls_s": [r["wall_s"] for r in rows],
                         "loops_s": [r["loop_s"] for r in rows], "steps": fastest["steps"],
                         "tip": fastest["tip"], "loads": [r["load"] for r in rows]}
    gauss = min(runs["gauss"], key=lambda r: r["wall_s"])
    seconds = np.asarray(gauss["rebuilds"]["seconds"])
    summary["gauss"].update(rebuilds=gauss["rebuilds"], fit=fit(gauss["rebuilds"]),
                            parts=gauss["parts"],
                            rebuild_s=float(seconds.sum()),
                            rebuild_share=float(seconds.sum() / gauss["loop_s"]))
    summary["ratio"] = summary["gauss"]["wall_s"] / summary["lattice"]["wall_s"]
    (out / f"gauss_band_rebuild_{label}.json").write_text(json.dumps(summary, indent=1))
    return summary


def report(out: Path) -> Path:
    """``gauss_band_rebuild.md`` from every label's JSON in ``out``."""
    lines = ["# Gauss band rebuilds (benchmarks/gauss_band_rebuild.py)", "",
             "Whole default-job-sized runs from the command line (`python -m sphpf.run "
             "narrow_band=gauss` against the lattice band's `python -m sphpf.run`), Numba and "
             "discretization caches warm, the two alternating; wall = process start to exit "
             "(best of the repeats, median beside it).", "",
             "| label | threads | Gauss wall (s) | lattice wall (s) | Gauss / lattice | Gauss "
             "loop (s) | lattice loop (s) | rebuilds | rebuild (s) | share of loop | "
             "load (1 min) |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    results = [json.loads(path.read_text())
               for path in sorted(out.glob("gauss_band_rebuild_*.json"))]
    for r in results:
        g, lat = r["gauss"], r["lattice"]
        loads = g["loads"] + lat["loads"]
        lines.append(
            f"| {r['label']} | {r['threads']} | {g['wall_s']:.1f} ({g['median_wall_s']:.1f}) | "
            f"{lat['wall_s']:.1f} ({lat['median_wall_s']:.1f}) | {r['ratio']:.2f} | "
            f"{min(g['loops_s']):.1f} | {min(lat['loops_s']):.1f} | "
            f"{len(g['rebuilds']['seconds'])} | {g['rebuild_s']:.2f} | "
            f"{100 * g['rebuild_share']:.1f} % | {min(loads):.1f}-{max(loads):.1f} |")
    split = [f"{r['label']}: rows (stencil and Eq. 34) {r['gauss']['parts']['rows']:.2f} s, "
             f"the bound's measurement {r['gauss']['parts']['bound']:.2f} s, the rest (sets, "
             "coefficient set, the solver's band) "
             f"{r['gauss']['rebuild_s'] - sum(r['gauss']['parts'].values()):.2f} s"
             for r in results if "parts" in r["gauss"]
             and not np.isnan(r["gauss"]["parts"]["rows"])]
    if split:
        lines += ["", "Of the Gauss run's rebuild seconds: " + "; ".join(split) + "."]
    lines += ["", "tip(0.2) with all digits: " + "; ".join(
        f"{r['label']}: Gauss {r['gauss']['tip']!r}, lattice {r['lattice']['tip']!r}"
        for r in results) + ".", "",
              "## The fit seconds = a + b added + c size over the Gauss run's rebuilds", "",
              "| label | a (ms) | b (us per row added) | c (us per active point) | rms (ms) | "
              "corr(added, size) |", "|---|---|---|---|---|---|"]
    for r in results:
        f = r["gauss"]["fit"]
        lines.append(f"| {r['label']} | {f['a_ms']:.1f} | {f['b_us_per_added']:.2f} | "
                     f"{f['c_us_per_size']:.2f} | {f['rms_ms']:.1f} | "
                     f"{f['corr_added_size']:.2f} |")
    for r in results:
        log = {key: np.asarray(value) for key, value in r["gauss"]["rebuilds"].items()}
        groups = np.array_split(np.argsort(log["size"], kind="stable"), BINS)
        lines += ["", f"## {r['label']}: rebuild time against rows added and band size "
                  f"({len(log['size'])} rebuilds in {BINS} groups by size)", "",
                  "| active points | rows added (mean) | ms per rebuild (mean) | ms per 1000 "
                  "added |", "|---|---|---|---|"]
        for group in groups:
            ms, added = 1e3 * log["seconds"][group].mean(), log["added"][group].mean()
            lines.append(f"| {log['size'][group].min()}-{log['size'][group].max()} | "
                         f"{added:.0f} | {ms:.1f} | {1e3 * ms / max(added, 1):.1f} |")
    path = out / "gauss_band_rebuild.md"
    path.write_text("\n".join(lines) + "\n")
    return path


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--label", default="after")
    parser.add_argument("--code", type=Path, default=ROOT)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results")
    arguments = parser.parse_args()
    arguments.out.mkdir(parents=True, exist_ok=True)
    measure(arguments.code.resolve(), arguments.label, arguments.repeats, arguments.out)
    print(report(arguments.out))
