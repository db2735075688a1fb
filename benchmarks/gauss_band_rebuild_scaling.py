"""Issue 28's "rebuild cost grows with the particles added, not with the band's size", with the
two taken apart: in a whole run the band grows as the dendrite does, so the rows added at a
rebuild and the band's size rise together (correlation 0.98 in ``gauss_band_rebuild.md``) and
a fit cannot tell them apart. Here the interface is set by hand: psi a tanh circle (the
orientation studies' width 0.0282843) of radius R on the Gauss band of the disk's mesh at
0.04, a rebuild at R (its rows built, not timed), then rebuilds at R + d, R + 2 d, R + 3 d,
each timed: the same band size, the same ring of new points, at each R. d shrinks as 1/R so
that each ring adds about the same points at every R; a second series keeps R and widens d.

    python benchmarks/gauss_band_rebuild_scaling.py [--band transfer|shared] [--repeats 3]
        [--out DIR] [--cache DIR]

(``--cache``: the domain particles' discretization cached there, built once for the fresh
steppers; it changes no rebuild.)

One thread (``NUMBA_NUM_THREADS`` as given); rebuilds are the stepper's own
(:meth:`sphpf.steppers.gauss_band.GaussBandStepper.rebuild`), split into its rows (stencil and
Eq. 34), the bound's measurement (ARPACK over the whole active operator) and the rest (sets,
coefficient set, the solver's band). Writes ``gauss_band_rebuild_scaling_<band>.md``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

BANDS = {"transfer": [], "shared": ["narrow_band.coupling=shared", "narrow_band.spacing=0.02"]}
WIDTH = 0.0282843  # the tanh seed's width (the orientation studies')
RING = 0.024  # d = RING / R: about the same points added at every R


def circle(x, radius):
    r = np.hypot(x[:, 0] - 3.0, x[:, 1] - 3.0)
    return 0.5 * (1.0 - np.tanh((r - radius) / WIDTH))


def rebuild_at(stepper, radius):
    """psi a circle of ``radius`` on the cloud and its ghosts, then one rebuild; its log."""
    cloud = stepper.cloud
    stepper.solver.psi[:] = circle(cloud.x[cloud.parent_of(np.arange(cloud.size))], radius)
    parts = dict(stepper.rebuild_parts)
    stepper.rebuild()
    log = stepper.rebuild_log
    rows = stepper.rebuild_parts["rows"] - parts["rows"]
    bound = stepper.rebuild_parts["bound"] - parts["bound"]
    ms = 1e3 * log["seconds"][-1]
    return {"R": radius, "added": log["added"][-1], "size": log["size"][-1], "ms": ms,
            "rows_ms": 1e3 * rows, "bound_ms": 1e3 * bound,
            "rest_ms": ms - 1e3 * (rows + bound)}


def series(stepper, radii, rings):
    out = []
    for radius, d in zip(radii, rings, strict=True):
        rebuild_at(stepper, radius)  # this band's rows: built, not timed
        for k in (1, 2, 3):
            out.append({**rebuild_at(stepper, radius + k * d), "d": d})
    return out


def table(rows) -> list[str]:
    lines = ["| R | d | active points | rows added | rebuild (ms) | rows (ms) | bound (ms) | "
             "rest (ms) | ms per 1000 added |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['R']:.3f} | {r['d']:.4f} | {r['size']} | {r['added']} | "
                     f"{r['ms']:.1f} | {r['rows_ms']:.1f} | {r['bound_ms']:.1f} | "
                     f"{r['rest_ms']:.1f} | "
                     f"{1e3 * r['ms'] / max(r['added'], 1):.1f} |")
    return lines


def fit(rows) -> str:
    added = np.array([r["added"] for r in rows], float)
    size = np.array([r["size"] for r in rows], float)
    parts = {}
    for key in ("ms", "rows_ms", "bound_ms", "rest_ms"):
        y = np.array([r[key] for r in rows])
        a, b, c = np.linalg.lstsq(np.column_stack([np.ones_like(added), added, size]), y,
                                  rcond=None)[0]
        parts[key] = f"{a:.1f} ms + {1e3 * b:.1f} us x added + {1e3 * c:.2f} us x size"
    corr = np.corrcoef(added, size)[0, 1]
    return (f"least squares over all rebuilds (corr(added, size) = {corr:.2f}): rebuild "
            f"{parts['ms']}; rows {parts['rows_ms']}; bound {parts['bound_ms']}; rest "
            f"{parts['rest_ms']}")


def least(runs):
    """Each rebuild's fastest of the repeats, column by column (the sets are the same in
    every repeat: a rebuild depends on psi and the rows built before, not on timing)."""
    out = []
    for same in zip(*runs, strict=True):
        assert len({(r["added"], r["size"]) for r in same}) == 1
        out.append({**same[0], **{key: min(r[key] for r in same) for key in
                                  ("ms", "rows_ms", "bound_ms", "rest_ms")}})
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--band", choices=sorted(BANDS), default="transfer")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--cache", type=Path, default=None)
    args = parser.parse_args()
    cache = [] if args.cache is None else ["cache.enabled=true", f"cache.dir={args.cache}"]
    from hydra import compose, initialize_config_dir

    import sphpf.run as entry
    from sphpf.runner import validate
    from sphpf.scenes.dendrite import problem
    from sphpf.steppers.gauss_band import GaussBandStepper

    # the Gauss band's default job (python -m sphpf.run narrow_band=gauss ...), composed
    with initialize_config_dir(config_dir=str(entry.CONF_DIR), version_base="1.3"):
        config = validate(entry.to_config(compose(config_name="config", overrides=[
            "narrow_band=gauss", f"scene.width={WIDTH}", *BANDS[args.band], *cache])))

    def fresh():  # a stepper with no rows built beyond its first band's (the seed's)
        stepper = GaussBandStepper(config, problem(config))
        rebuild_at(stepper, 0.3)  # compiles the kernels
        return stepper

    radii = [0.4, 0.8, 1.6, 2.4]
    by_size, by_added = [], []
    for _ in range(args.repeats):
        by_size.append(series(fresh(), radii, [RING / r for r in radii]))
        # rings of 1x, 4x and 16x the points at one band size, each on rows not built yet:
        # its own stepper
        by_added.append([row for d in (0.005, 0.02, 0.08) for row in
                         series(fresh(), [1.2], [d])])
    by_size, by_added = least(by_size), least(by_added)
    stepper = fresh()
    cloud = stepper.cloud
    head = [f"# Gauss band rebuilds, size and rows added apart ({args.band}; "
            f"benchmarks/gauss_band_rebuild_scaling.py)", "",
            f"The disk's mesh at 0.04, {cloud.n} band points (degree {cloud.degree}, "
            f"{cloud.vertices} of them vertices, mean spacing {cloud.spacing:.4f}), "
            f"{stepper.kernel.family} rows; NUMBA_NUM_THREADS="
            f"{os.environ.get('NUMBA_NUM_THREADS', 'all')}, each rebuild the fastest of "
            f"{args.repeats} repeats (column by column), load (1 min) "
            f"{os.getloadavg()[0]:.2f} at the end, {time.strftime('%Y-%m-%d %H:%M')} UTC.", "",
            "## The same ring added at each band size (d = 0.024 / R)", ""]
    text = [*head, *table(by_size), "",
            "## One band size, wider rings (R = 1.2, each width on a fresh stepper)", "",
            *table(by_added), "", fit(by_size + by_added), ""]
    path = args.out / f"gauss_band_rebuild_scaling_{args.band}.md"
    path.write_text("\n".join(text))
    print("\n".join(text))


if __name__ == "__main__":
    main()
