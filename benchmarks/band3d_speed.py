"""The 3D band's step against the all-particle 3D step (issue 30, item 2), on
test_kr_particles_3d's reduced case (karma_rappel_1998, a 5 W0 corner seed in a 16 W0
octant): band nodes at 0.8 W0 (phi and U, ``narrow_band=fine_heat``) over domain particles
at 1.6 W0, against every lattice particle at 0.8 W0, each stepped from its build to t = 10
tau0 in this process (the first steps compile; the timed window is the steps after t = 2,
outside the driver: no probes).

    NUMBA_NUM_THREADS=1 python benchmarks/band3d_speed.py

Prints per method the steps, wall seconds, the phase-field node updates per second (the
band: active nodes times phi substeps, every kernel of the step included: the coefficient
halo, U on the band, the coarse heat, the latent deposit; the particles: particles per
step) and the machine's load average. ``sys.path`` takes the checkout's root.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from conftest import composed  # noqa: E402

from sphpf.scenes.kr_steady_tip3d import problem  # noqa: E402
from sphpf.steppers import build  # noqa: E402

CASE = ["scene=kr_steady_tip", "geometry=octant", "geometry.length=16", "scene.radius=5",
        "t_end=10", "output.plot=false", "solver=sph_pfm", "particles=lattice",
        "kernel=mls_s4"]
METHODS = {"band": (["narrow_band=fine_heat", "narrow_band.spacing=0.8",
                     "particles.spacing=1.6"], True),
           "particles": (["narrow_band=off", "particles.spacing=0.8"], False)}


def measure(name: str) -> dict:
    overrides, band = METHODS[name]
    config = composed(*CASE, *overrides, base=())
    stepper = build(config, problem(config), band)
    while stepper.t < 2.0:  # compiled and past the first steps
        stepper.advance()
    updates, steps, start = 0, 0, time.perf_counter()
    while stepper.t < 10.0 - 1e-9:
        if band:
            updates += len(stepper.solver.active) * stepper.solver.substeps
        else:
            updates += stepper.n
        stepper.advance()
        steps += 1
    seconds = time.perf_counter() - start
    return {"steps": steps, "seconds": seconds, "updates_per_second": updates / seconds,
            "t": stepper.t}


def main() -> None:
    print(f"NUMBA_NUM_THREADS={os.environ.get('NUMBA_NUM_THREADS')}, load average before: "
          f"{os.getloadavg()}")
    for name in METHODS:
        result = measure(name)
        print(f"{name}: {result['steps']} steps to t = {result['t']:.3f} in "
              f"{result['seconds']:.3f} s, {result['updates_per_second']:.4g} phase-field "
              "node updates per second")
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
