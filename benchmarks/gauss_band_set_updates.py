"""A Gauss band rebuild's sets (issue 28): the search from scratch
(:func:`sphpf.discretization.gauss_band.band_sets` and ``coefficient_set``, the rebuild's
sets before the marks) against the marks' update (:class:`sphpf.discretization.band_marks.
BandMarks`, the stepper's), in one process on the same bands, CPU time (``time.
process_time``: a loaded machine's waits left out). The bands are those of
``gauss_band_rebuild_scaling.py``: psi a tanh circle of radius R on the shared band at 0.02
(issue 28's criterion-A cloud: the disk's mesh at 0.04, degree 1 and the vertices), then
R + d, R + 2 d, R + 3 d with d = 0.024 / R (about the same ring added at each size); each
rebuild's sets from both, asserted equal (active, watch, new, coefficient), the search's
time the least of 3 (it keeps no state), the update's its one pass (it does).

    python benchmarks/gauss_band_set_updates.py [--cache DIR] [--out DIR]

Writes ``gauss_band_set_updates.md``.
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

WIDTH = 0.0282843  # the tanh seed's width (the orientation studies')
RING = 0.024


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results")
    parser.add_argument("--cache", type=Path, default=None)
    args = parser.parse_args()
    from hydra import compose, initialize_config_dir

    import sphpf.run as entry
    from sphpf.discretization import gauss_band as gb
    from sphpf.runner import validate
    from sphpf.scenes.dendrite import problem
    from sphpf.steppers.gauss_band import GaussBandStepper

    cache = [] if args.cache is None else ["cache.enabled=true", f"cache.dir={args.cache}"]
    with initialize_config_dir(config_dir=str(entry.CONF_DIR), version_base="1.3"):
        config = validate(entry.to_config(compose(config_name="config", overrides=[
            "narrow_band=gauss", "narrow_band.coupling=shared", "narrow_band.spacing=0.02",
            f"scene.width={WIDTH}", *cache])))
    stepper = GaussBandStepper(config, problem(config))
    cloud, marks = stepper.cloud, stepper.marks
    x = cloud.x[cloud.parent_of(np.arange(cloud.size))]

    def circle(radius):
        return 0.5 * (1.0 - np.tanh((np.hypot(x[:, 0] - 3.0, x[:, 1] - 3.0) - radius) / WIDTH))

    lines = ["| R | active points | new | search (ms) | update (ms) | search / update |",
             "|---|---|---|---|---|---|"]
    for start in (0.4, 0.8, 1.6, 2.4):
        stepper.solver.psi[:] = circle(start)
        stepper.rebuild()  # this band's rows and marks, not timed
        for k in (1, 2, 3):
            psi, previous = circle(start + k * RING / start), stepper.sets.active
            sets = gb.band_sets(cloud, psi, stepper.nb.tol, stepper.pairs, *stepper.widths,
                                previous, marks.grid)
            stepper.rows_for(sets.new)  # the rows both need, not timed
            search = np.inf
            for _ in range(3):
                clock = time.process_time()
                sets = gb.band_sets(cloud, psi, stepper.nb.tol, stepper.pairs,
                                    *stepper.widths, previous, marks.grid)
                coefficient = gb.coefficient_set(cloud, stepper.rows, sets.active)
                search = min(search, time.process_time() - clock)
            clock = time.process_time()
            updated, left = marks.update(psi)
            coefficient_now = marks.coefficient(stepper.rows, updated, left)
            update = time.process_time() - clock
            for name in ("active", "watch", "new"):
                assert np.array_equal(getattr(updated, name), getattr(sets, name)), name
            assert np.array_equal(coefficient_now, coefficient)
            stepper.rows_for(coefficient_now)
            stepper.sets = gb.with_coefficients(updated, coefficient_now)
            lines.append(f"| {start + k * RING / start:.3f} | {len(sets.active)} | "
                         f"{len(sets.new)} | {1e3 * search:.2f} | {1e3 * update:.2f} | "
                         f"{search / update:.0f} |")
            print(lines[-1], flush=True)
    text = ["# Gauss band rebuild sets: the search from scratch against the marks' update "
            "(benchmarks/gauss_band_set_updates.py)", "",
            f"The shared band at 0.02 on the disk's mesh at 0.04, {cloud.n} band points; "
            f"NUMBA_NUM_THREADS={os.environ.get('NUMBA_NUM_THREADS', 'all')}, CPU time, load "
            f"(1 min) {os.getloadavg()[0]:.2f} at the end, {time.strftime('%Y-%m-%d %H:%M')} "
            "UTC; the sets of both equal at every rebuild.", "", *lines, ""]
    path = args.out / "gauss_band_set_updates.md"
    path.write_text("\n".join(text))
    print("\n".join(text))


if __name__ == "__main__":
    main()
