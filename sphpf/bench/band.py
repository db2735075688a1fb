"""The phase-field steps of :mod:`sphpf.bench` (``python -m sphpf.bench``) that need a scene:
Karma and Rappel's model (``model=karma_rappel_1998``) on

- ``band``: the 3D lattice band (:class:`sphpf.solvers.band3d.Band3Stepper`): scene
  ``kr_steady_tip`` in the octant, a corner seed of radius ``R`` in a box of about ``3.2 R``
  (``narrow_band=fine_heat``, band spacing 0.8 W0 over domain particles at 1.6 W0, the
  default stencil), ``R`` chosen so that the band has about ``n`` active nodes;
- ``band2d``: the 2D lattice band (:class:`sphpf.solvers.band.BandStepper`) on the same
  case in the quarter square (``pfhub_bm3``'s geometry, the same spacings), the seed's
  radius at most :data:`MAX_RADIUS` (about 4,700 active nodes);
- ``fd`` in 3D: the 3D finite-difference step (:mod:`sphpf.solvers.fd3d`, the 19-point
  update) on about ``n`` cells of a spherical seed.

A band's step is its solver's ``step()`` (one heat step: ``substeps`` phi steps with U on
the band, the coarse heat, the latent deposit; no rebuild), timed after a few steps (the
compile); its rate is active nodes times phi substeps per second, and its bytes the arrays
it must read or write at least once (:func:`band_bytes`). The configs come from Hydra's
compose API (this is the benchmark's entry point).
"""

from __future__ import annotations

import math
import time

import numpy as np

from sphpf.bench.timing import best_seconds
from sphpf.models.karma_rappel import KarmaRappelParams
from sphpf.solvers import fd3d
from sphpf.solvers.band_kernels import DEPOSIT_CHUNKS

#: the case the band kinds scale: (band, particle) spacings in W0; active nodes at radius 5
SPACINGS = (0.8, 1.6)
#: about this many active nodes at seed radius 5 after the first steps (measured: 3380 in
#: 3D, 15,391 at R = 14.9, so ~ R^1.4 there, the band's width fixed; 2D: ~ R)
ACTIVE_AT_5 = {3: 3380, 2: 233}
GROWTH = {3: 1.4, 2: 1.0}
#: the largest seed radius (2D: its box's particles grow as R^2 while its band grows as R)
MAX_RADIUS = {3: 60.0, 2: 100.0}


def composed(*overrides):
    """The config of ``python -m sphpf.run <overrides>`` (Hydra's compose API)."""
    from hydra import compose, initialize_config_dir

    import sphpf.run as entry

    with initialize_config_dir(config_dir=str(entry.CONF_DIR), version_base="1.3"):
        return entry.to_config(compose(config_name="config",
                                       overrides=["cache.enabled=false", *overrides]))


def band_case(n: int, dimension: int) -> tuple[list[str], float, float]:
    """The overrides of a band of about ``n`` active nodes, its seed radius and box edge."""
    band, particles = SPACINGS
    radius = min(max(5.0, 5.0 * (n / ACTIVE_AT_5[dimension]) ** (1.0 / GROWTH[dimension])),
                 MAX_RADIUS[dimension])
    length = particles * math.ceil((3.2 * radius) / particles)
    if dimension == 3:
        scene = ["scene=kr_steady_tip", "geometry=octant"]
    else:
        scene = ["scene=pfhub_bm3"]
    return ([*scene, f"geometry.length={length:g}", f"scene.radius={radius:.6g}",
             "output.plot=false", "solver=sph_pfm", "particles=lattice", "kernel=mls_s4",
             "narrow_band=fine_heat", f"narrow_band.spacing={band:g}",
             f"particles.spacing={particles:g}"], radius, length)


def band_bytes(solver) -> int:
    """What one ``step()`` of a band solver must read or write at least once: per phi
    substep phi over the coefficient nodes, their coefficients written and read (with the
    ghosts'), the active nodes' phi, U, dphi (read and written) and their ids; per U
    substep on the band U read and written at the active nodes, the source read; per step
    the coarse heat's rows (indptr, indices, weights), U and U_new, the transfer rows of
    the active and ring nodes and the deposit's chunk sums."""
    ops, f = solver.ops, 8
    active = len(solver.active)
    coefficient = len(solver.coefficient)
    width = solver._coef.size // len(solver.psi)
    ghosts = len(getattr(getattr(solver, "mirrors", None), "coefficient_ghosts", ()))
    phi_substep = (f * coefficient * (1 + width) + f * width * (coefficient + ghosts)
                   + f * active * 6 + 8 * (active + coefficient))
    fine = solver.fine_substeps * f * active * 3 if solver.U_fine is not None else 0
    rows = len(solver.active) + len(getattr(solver, "ring", ()))
    step = (ops.indptr.nbytes + solver._indices.nbytes + ops.laplacian.nbytes
            + 2 * solver.T.nbytes + rows * (solver.row_index.shape[1] * 16 + 8)
            + DEPOSIT_CHUNKS * ops.n_domain * f)
    return int(solver.substeps * (phi_substep + fine) + solver.heat_substeps * step)


def measure_band(n: int, repeats: int, dimension: int) -> dict:
    """The 3D (``dimension=3``) or 2D band's KR step with about ``n`` active nodes."""
    from sphpf.steppers import build

    overrides, radius, length = band_case(n, dimension)
    config = composed(*overrides)
    scene = __import__(f"sphpf.scenes.{'kr_steady_tip3d' if dimension == 3 else 'pfhub_bm3'}",
                       fromlist=["problem"])
    start = time.perf_counter()
    stepper = build(config, scene.problem(config), True)
    build_seconds = time.perf_counter() - start
    solver = stepper.solver
    inner = max(3, int(2e6 // (81 * len(solver.active) * solver.substeps)))
    best = best_seconds(solver.step, repeats, inner, warm=3)
    updates = len(solver.active) * solver.substeps
    return {"size": int(len(solver.active)), "seconds_per_step": best,
            "node_updates_per_second": updates / best,
            "pair_updates_per_second": updates * len(solver.offsets) / best,
            "bytes_per_step": band_bytes(solver), "substeps": int(solver.substeps),
            "fine_substeps": int(solver.fine_substeps),
            "heat_substeps": int(solver.heat_substeps),
            "coefficient_nodes": int(len(solver.coefficient)),
            "stencil": int(len(solver.offsets)), "domain_particles": int(solver.ops.n_domain),
            "radius": radius, "length": length, "build_seconds": build_seconds}


def measure_fd3d(n: int, repeats: int) -> dict:
    """The 3D FD step of (KR3)-(KR4) (19-point) on about ``n`` cells of the unit-W0 grid."""
    cells = max(3, int(round(n ** (1 / 3))))
    params, dx = KarmaRappelParams(), 0.8
    grid = fd3d.Grid3(cells, cells, cells, dx)
    r = np.linalg.norm(grid.centres(), axis=1).reshape(grid.shape)
    state = fd3d.new_state(np.tanh((0.4 * cells * dx - r) / (math.sqrt(2.0) * params.W0)),
                           np.full(grid.shape, -0.55))
    dt = 0.5 * fd3d.stable_dt(params, dx, 19)["dt_max"]
    rotation, unit = fd3d.crystal_rotation(params.theta0), fd3d.ones_like(state)

    def step():
        fd3d.step(state, params, dx, dt, 19, rotation, unit)

    best = best_seconds(step, repeats, max(3, int(2e6 // cells**3)))
    # phi, U read; phi_new, U_new written; W^2 and A (4 fields) written and read; the unit
    fields = (state.psi, state.T, state.psi_new, state.T_new, unit)
    return {"size": cells**3, "seconds_per_step": best,
            "node_updates_per_second": cells**3 / best,
            "pair_updates_per_second": 19 * cells**3 / best,
            "bytes_per_step": int(sum(a.nbytes for a in fields)
                                  + 2 * (state.W2.nbytes + state.flux.nbytes))}
