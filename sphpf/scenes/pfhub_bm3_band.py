"""Scene ``pfhub_bm3`` with ``narrow_band=on``: PFHub benchmark 3 (Karma-Rappel) with phi on
a band of lattice nodes of spacing ``narrow_band.spacing`` (in W0) around the interface and U
on coarser domain particles everywhere (``particles.spacing``), so that the 960 W0 square
costs what its interface costs, not its area.

The loop is :mod:`sphpf.scenes.dendrite_band`'s (paper section 3, steps 1-5) with the
Karma-Rappel update (:data:`sphpf.solvers.band.BAND_ADVANCE`): the band's index sets and
its rebuild predicate read ``(phi + 1) / 2`` (:func:`sphpf.solvers.band.phase_of`), so
``narrow_band.tol``, ``half_width`` and ``rebuild_margin`` mean what they mean for
Kobayashi's psi, in interface widths of 3.107 W0 (:data:`karma_rappel.WIDTH_PER_W0`). U
reaches the band by Eq. 34 rows, the latent heat ``1/2 dphi`` goes back through their
transpose (``sum_d V_d dU_d = 1/2 sum_b V_b dphi_b``), and each field steps at its own
explicit bound (:func:`sphpf.solvers.band.band_schedule`). With ``narrow_band.fine_heat``
U is stepped on the band's nodes too, at their resolution (:mod:`sphpf.solvers.band`: U on
the band), with as many heat substeps per phi step as the band Laplacian's bound for D
needs. On a box lattice the domain particles' heat sweep runs as one stencil
(:mod:`sphpf.solvers.lattice_heat`).

Recorded as the full run (:mod:`sphpf.scenes.pfhub_bm3`), measured on the band's lattice:
``solid_area`` (``sum_n V_n (phi_n + 1) / 2`` over the inside nodes; outside the band they
hold +-1), ``tip_phi0``/``tip_phi05`` along the lattice row y = 0, ``free_energy`` (KR5:
the gradient term on the band's coefficient nodes by Eq. 19, ``f_chem`` on every inside
node with U by Eq. 34 on the active nodes and from the nearest domain particle elsewhere,
where ``f_chem`` is linear in U), and the band's own records: ``band_particles``,
``band_rebuilds``, ``band_margin`` (the phi = 0 contour's distance to the band's edge),
``latent_released``/``heat_gained`` (the balance's two sides). The final fields are on the
domain particles (phi read bilinearly from the lattice), the phi = 0 contour on the lattice.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import platform
import resource
import time

import numpy as np
import xarray as xr
from scipy.spatial import cKDTree

from sphpf import ConfigError, NumericalError
from sphpf.config import fail
from sphpf.discretization import band, band_rows, band_stencil
from sphpf.discretization.build import discretize
from sphpf.io import Checkpoints, pack, unpack
from sphpf.models import karma_rappel
from sphpf.progress import Progress, StopRequests
from sphpf.scenes.band_keys import band_kernel, check_band_keys, check_half_width
from sphpf.scenes.dendrite import walls
from sphpf.scenes.dendrite_band import BAND_SETS, fine_heat, rebuild_band
from sphpf.scenes.pfhub_bm3 import (
    DEFAULT_T_END,
    LEVELS,
    dataset,
    initial_phi,
    model_params,
    scene_spacing,
    tips,
    zero_contour,
)
from sphpf.scenes.schedule import RecordLoop, record_schedule, run_time, step_count
from sphpf.solvers.band import (
    BandStepper,
    band_schedule,
    interpolate_rows,
    phase_of,
    psi_dt_bound,
)
from sphpf.solvers.lattice_heat import heat_sweep, lattice_stencil
from sphpf.solvers.sph_pfm import growth_horizon, step_bounds

log = logging.getLogger(__name__)


def band_spacing(config) -> float:
    """``narrow_band.spacing`` W0, or half the domain particles' spacing when it is null."""
    nb = config.narrow_band.spacing
    return nb * config.model.W0 if nb is not None else 0.5 * scene_spacing(config)


def validate(config) -> None:
    """The ``narrow_band.*`` keys for the benchmark; a band too narrow or too coarse for the
    interface (3.107 W0 wide) is refused naming its key."""
    nb = config.narrow_band
    if not nb.enabled:
        return
    check_band_keys(config, " (in W0)")
    if nb.psi_dt_safety is not None:  # its schedule is band_schedule's, at both bounds
        fail("narrow_band.psi_dt_safety", nb.psi_dt_safety, "null for scene=pfhub_bm3 (each "
             "field steps at scene.dt_safety of its own bound)")
    width = karma_rappel.WIDTH_PER_W0 * config.model.W0
    spacing = band_spacing(config)
    if spacing > 0.5 * width:
        fail("narrow_band.spacing", spacing / config.model.W0,
             f"at least 2 band nodes per interface width ({width:.4g} = "
             f"{karma_rappel.WIDTH_PER_W0:.4g} model.W0): <= {0.5 * width / config.model.W0:.4g}")
    if spacing > scene_spacing(config) * (1.0 + 1e-9):
        fail("narrow_band.spacing", spacing / config.model.W0,
             f"no coarser than the domain particles (particles.spacing "
             f"{scene_spacing(config):g}): the band carries the interface's resolution")
    check_half_width(nb, band_kernel(config).h * spacing, width)


def schedule(config, params, band_dt, bounds) -> tuple[float, int, int]:
    """``(dt_psi, psi_substeps, heat_substeps)``: at the bounds (``dt=auto``), or a given
    psi step under both (one heat step of as many substeps as its bound needs)."""
    dt = config.dt if config.dt is not None else config.model.dt
    psi_bound = psi_dt_bound(band_dt, params)
    if dt == "auto":
        return band_schedule(psi_bound, bounds.heat, bounds.feedback, config.scene.dt_safety)
    if dt >= psi_bound or dt >= bounds.feedback:
        raise ConfigError(f"dt = {dt:g} is not allowed: above the stability bound (band phi "
                          f"dt < {psi_bound:.4g}, latent feedback dt < {bounds.feedback:.4g}); "
                          "use dt=auto")
    return float(dt), 1, math.floor(dt / bounds.heat) + 1  # each substep under the bound


def axis_row(lattice: band.Lattice, length: float) -> np.ndarray:
    """The inside lattice nodes on y = 0 (the bottom wall), by x: the tips' ray."""
    j = int(round(-lattice.origin[1] / lattice.spacing))
    i = np.arange(lattice.nx)
    x = lattice.origin[0] + lattice.spacing * i
    ids = j * lattice.nx + i[(x > -1e-9 * lattice.spacing) & (x < length + 1e-9)]
    return ids[lattice.inside[ids]]


def free_energy(stepper: BandStepper, lattice, sets, inside, nearest, params) -> float:
    """(KR5) on the lattice (module docstring): the gradient term on the coefficient nodes,
    ``f_chem`` on every inside node."""
    phi = stepper.psi
    U = stepper.T[nearest]
    if stepper.U_fine is not None:  # U on the band
        U_active = stepper.U_fine[sets.active]
    else:
        U_active = np.empty(len(sets.active))
        interpolate_rows(stepper.T, sets.active, stepper.row_of, stepper.row_index,
                         stepper.row_weight, U_active)
    U_lattice = np.zeros(lattice.size)
    U_lattice[inside] = U
    U_lattice[sets.active] = U_active
    c = sets.coefficient[lattice.inside[sets.coefficient]]
    diff = phi[c[:, None] + stepper.offsets[None, :]] - phi[c, None]
    gx, gy = diff @ stepper.dNdx, diff @ stepper.dNdy  # Eq. 19
    W, _ = karma_rappel.anisotropy_of_angle(np.arctan2(gy, gx), params)
    gradient = float(lattice.volume[c] @ (0.5 * W**2 * (gx**2 + gy**2)))
    chem = karma_rappel.chemical_energy(phi[inside], U_lattice[inside], params.coupling)
    return gradient + float(lattice.volume[inside] @ chem)


def run(config, checkpoints: Checkpoints | None = None, default_t_end: float = DEFAULT_T_END,
        record_interval: float | None = None, observer=None) -> xr.Dataset:
    """The benchmark's loop on the band. ``checkpoints`` (optional) saves the loop's state
    every ``output.checkpoint_every`` steps and on a stop request, and holds the state to
    resume from (as :func:`sphpf.scenes.dendrite_band.run`'s: the band's sets and rows, the
    records, the time steps as they were). A scene built on this loop
    (:mod:`sphpf.scenes.kr_steady_tip`) gives its own ``default_t_end`` (``t_end`` null),
    ``record_interval`` (time between records, instead of ``output.every`` steps) and
    ``observer``: called at each record as ``observer(lattice, phi)``, it returns more
    values to record, which land in the result as series over ``time`` with
    ``observer.names[key] = (long_name, units)``."""
    clock = time.perf_counter()
    params = model_params(config)
    nb = config.narrow_band
    disc = discretize(config, scene_spacing(config))
    x, n = disc.particles.x, len(disc.particles)
    spacing = band_spacing(config)
    width = params.interface_width
    # wall ghosts two stencil radii deep: a coefficient node past a wall reads one more
    kernel = band_kernel(config)
    lattice = band.make_lattice(disc.domain, spacing, 2.0 * kernel.h)
    stencil = band_stencil.lattice_stencil(kernel, spacing, lattice.nx, nb.stencil)
    report = band_stencil.stencil_report(stencil)
    horizon = growth_horizon(params, run_time(config, default_t_end))
    bounds = step_bounds(disc.ops, params, disc.spectrum(horizon))
    if report.growing or bounds.growing:
        raise NumericalError("the band's lattice Laplacian or the domain particles' Laplacian "
                             "has modes that grow at any dt: choose another kernel, kernel.h "
                             "or kernel.laplacian")
    dt_psi, psi_substeps, heat_substeps = schedule(config, params, report.dt_max, bounds)
    heat_stencil = lattice_stencil(np.vstack([x, disc.ghosts.x]), n, disc.ops.indptr,
                                   disc.ops.indices, disc.ops.laplacian, disc.particles.spacing)
    resume = checkpoints.resume if checkpoints is not None else None
    if resume is not None:  # the steps as they were (the spectra may differ in last bits)
        arrays = resume[0]
        dt_psi, psi_substeps = float(arrays["dt_psi"]), int(arrays["substeps"])
        heat_substeps = int(arrays["heat_substeps"])
    fine, fine_substeps = fine_heat(config, lattice, report, dt_psi, params.diffusivity)
    dt = dt_psi * psi_substeps
    steps = step_count(config, dt, default_t_end)
    log.info("%s on the band: %d domain particles (spacing %g, heat dt < %.4g), band "
             "spacing %g (phi dt < %.4g): dt_phi = %.4g x %d = dt %.4g, %d heat substeps, "
             "%d steps; heat sweep %s; U on the band: %s", config.scene.name, n,
             disc.particles.spacing, bounds.heat, spacing, psi_dt_bound(report.dt_max, params),
             dt_psi, psi_substeps, dt, heat_substeps, steps, heat_sweep(heat_stencil),
             f"{fine_substeps} substeps per phi step" if nb.fine_heat else "no")

    lattice_x = lattice.points()
    phi0 = initial_phi(lattice_x, config.scene.radius, params.W0)
    cells = dict(half_width_cells=nb.half_width * width / spacing,
                 margin_cells=nb.rebuild_margin * width / spacing, halo_cells=kernel.h)
    # resumed: the stored band and the rows of every node that had one (as dendrite_band)
    sets = band.band_sets(lattice, phase_of(phi0, params.name), nb.tol, **cells) \
        if resume is None else band.BandSets(**{key: arrays[f"band.{key}"] for key in BAND_SETS})
    band.check_reach(lattice, sets, stencil.offsets)
    rows, transfer = band_rows.transfer_rows(lattice, disc)

    transfer(sets.active if resume is None else arrays["rows_nodes"])
    to_domain = band.bilinear_rows(lattice, x)
    fine_sets = fine(sets) if fine is not None else None
    if fine_sets is not None and resume is None:
        transfer(fine_sets.ring)
    stepper = BandStepper(disc.ops, params, phi0, np.full(lattice.size, params.theta0),
                          np.full(n, params.undercooling), disc.particles.volume, stencil,
                          lattice.volume, dt_psi, psi_substeps, to_domain, nb.tol,
                          heat_substeps, heat_stencil, fine_substeps)
    stepper.fill_walls(lattice.ghost_ids, lattice.ghost_map)  # the seed's phi past the walls
    heat0 = float(disc.particles.volume @ stepper.T[:n])  # U^0's heat (before a restore)
    if resume is not None:
        stepper.restore(arrays)
    stepper.set_band(sets.active, sets.coefficient, sets.watch, rows,
                     band.ghost_rows(lattice, sets.active), fine_sets)
    if fine_sets is not None and resume is None:
        stepper.seed_fine(np.concatenate([sets.active, fine_sets.ring]))
    inside = np.flatnonzero(lattice.inside)
    nearest = cKDTree(x).query(lattice_x[inside])[1]  # U of f_chem off the band
    row = axis_row(lattice, config.geometry.length)
    area = config.geometry.length**2
    output = config.output if record_interval is None else dataclasses.replace(
        config.output, every=max(1, round(record_interval / dt)))
    record_steps, _ = record_schedule(steps, output)
    build_seconds = time.perf_counter() - clock

    keys = ("step", "t", "solid_area", "solid_fraction", "free_energy", *LEVELS, "phi_min",
            "phi_max", "band_particles", "band_rebuilds", "band_margin", "latent_released",
            "heat_gained", "elapsed")
    records = {key: [] for key in (*keys, *(observer.names if observer else ()))}
    rebuild_log = {"step": [], "added": [], "size": [], "seconds": []}
    loop_before = 0.0  # loop seconds of the run this one resumes (elapsed continues)
    if resume is not None:
        records.update(unpack("record", arrays))
        rebuild_log.update(unpack("rebuild", arrays))
        loop_before = float(resume[1].get("loop_seconds", 0.0))
        log.info("resumed at step %d of %d", stepper.steps, steps)

    def save_state() -> None:
        checkpoints.save(stepper.steps, {
            **stepper.state(), "rows_nodes": np.flatnonzero(rows.row_of >= 0),
            **{f"band.{key}": getattr(sets, key) for key in BAND_SETS},
            **pack("record", records), **pack("rebuild", rebuild_log)},
            loop_seconds=time.perf_counter() - start)

    def step() -> None:
        nonlocal sets
        stepper.step()
        if stepper.needs_rebuild():
            sets = rebuild_band(stepper, lattice, phase_of(stepper.psi, params.name), sets,
                                nb.tol, cells, stencil.offsets, rows, transfer, rebuild_log,
                                fine)

    progress = Progress(steps)
    start = time.perf_counter() - loop_before
    loop = RecordLoop(stepper, step, checkpoints, save_state, dt,
                      lambda: records["step"][-1] if records["step"] else 0)
    with StopRequests() as stop:
        # a band that cannot be rebuilt (NumericalError) ends the loop: keep what was recorded
        for _ in loop.targets(record_steps, records["step"], stop, errors=(NumericalError,)):
            bad = stepper.first_bad(karma_rappel.PHI_RANGE)
            if bad != -1:
                where = (f"band node {bad}, x = {lattice_x[bad].round(4).tolist()}, phi = "
                         f"{stepper.psi[bad]:.4g}" if bad >= 0 else
                         f"particle {-2 - bad}, U = {stepper.T[-2 - bad]:.4g}")
                loop.status = (f"blow-up at step {stepper.steps} (t = {stepper.steps * dt:.5g})"
                               f": {where}; phi must stay in {karma_rappel.PHI_RANGE}")
                log.error(loop.status)
                break
            phi_in = stepper.psi[inside]
            active_phi = stepper.psi[sets.active]
            solid_area = float(lattice.volume[inside] @ (0.5 * (phi_in + 1.0)))
            values = {
                "step": stepper.steps, "t": stepper.steps * dt, "solid_area": solid_area,
                "solid_fraction": solid_area / area,
                "free_energy": free_energy(stepper, lattice, sets, inside, nearest, params),
                **tips(lattice_x[row, 0], stepper.psi[row]),
                "phi_min": float(active_phi.min()), "phi_max": float(active_phi.max()),
                "band_particles": len(sets.active), "band_rebuilds": len(rebuild_log["step"]),
                "band_margin": band.band_margin(lattice, phase_of(stepper.psi, params.name),
                                                sets),
                "latent_released": stepper.latent_released,
                "heat_gained": float(disc.particles.volume @ stepper.T[:n]) - heat0,
                "elapsed": time.perf_counter() - start}
            if observer is not None:
                values.update(observer(lattice, stepper.psi))
            for key, value in values.items():
                records[key].append(value)
            progress.update(stepper.steps, stepper.steps * dt, values["tip_phi05"],
                            values["solid_fraction"])
    progress.close()
    wall = time.perf_counter() - start
    if not records["step"]:
        raise NumericalError(loop.status)
    phi_d = stepper.update_domain_psi().copy()
    lattice_phi = stepper.psi.reshape(lattice.ny, lattice.nx)
    grid_x = lattice.origin[0] + spacing * np.arange(lattice.nx)
    grid_y = lattice.origin[1] + spacing * np.arange(lattice.ny)
    keep_x = (grid_x > -1e-9) & (grid_x < config.geometry.length + 1e-9)
    keep_y = (grid_y > -1e-9) & (grid_y < config.geometry.length + 1e-9)
    contour = zero_contour(lattice_phi[np.ix_(keep_y, keep_x)], grid_x[keep_x], grid_y[keep_y])
    ds = dataset(records, phi_d, stepper.T[:n].copy(), x, disc.particles.volume, contour, dt)
    ds = ds.assign(walls(disc.domain)).assign(band_records(records, rebuild_log))
    if observer is not None:
        ds = ds.assign({key: ("time", np.asarray(records[key], dtype=float),
                              {"long_name": name, "units": units})
                        for key, (name, units) in observer.names.items()})
    ds.attrs.update({
        "status": loop.status, "solver": "sph_pfm", "narrow_band": "on",
        "steps": int(records["step"][-1]), "loop_seconds": wall,
        "build_seconds": build_seconds,
        "steps_per_second": float(records["step"][-1] / wall) if wall > 0 else 0.0,
        "seconds_per_step": float(wall / records["step"][-1]) if records["step"][-1] else 0.0,
        "peak_memory_kb": int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss),
        "cpu_architecture": platform.machine(), "cores": int(os.cpu_count() or 1),
        "coupling_lambda": float(params.coupling), "particles": int(n),
        "particle_spacing": float(disc.particles.spacing), "band_spacing": float(spacing),
        "dt_bound": float(min(psi_dt_bound(report.dt_max, params), bounds.feedback)),
        "heat_dt_bound": float(bounds.heat), "band_dt_psi": float(dt_psi),
        "band_substeps": int(psi_substeps), "heat_substeps": int(heat_substeps),
        "band_psi_dt_bound": float(psi_dt_bound(report.dt_max, params)),
        "band_stencil_size": int(len(stencil.offsets)), "band_stencil": nb.stencil,
        "band_kernel": kernel.family,
        "heat_sweep": heat_sweep(heat_stencil),
        "fine_heat": "on" if nb.fine_heat else "off", "fine_heat_substeps": int(fine_substeps),
        "band_rows_built": int(rows.count), "band_rows_seconds": float(rows.built_seconds),
        "band_rebuild_seconds": float(sum(rebuild_log["seconds"])),
        "lattice_nodes": int(lattice.size)})
    log.info("band: %d rebuilds, %d Eq. 34 rows, %d steps in %.1f s (build %.1f s)",
             len(rebuild_log["step"]), rows.count, records["step"][-1], wall, build_seconds)
    return ds


def band_records(records, rebuild_log) -> dict:
    """The band's series over ``time`` and its rebuild log over ``rebuild``."""
    unit = {"units": "1"}
    names = {
        "band_particles": "active narrow-band nodes",
        "band_rebuilds": "band rebuilds so far (cumulative)",
        "band_margin": "smallest distance from the phi = 0 contour to the band's edge",
        "latent_released": "1/2 sum_b V_b (phi_b - phi_b^0), latent heat released on the band",
        "heat_gained": "sum_d V_d (U_d - U_d^0) on the domain particles",
        "elapsed": "wall time of the time loop so far (records included)",
    }
    data = {key: ("time", np.asarray(records[key], dtype=float), {"long_name": name, **unit})
            for key, name in names.items()}
    data["elapsed"][2]["units"] = "s"
    data["rebuild_step"] = ("rebuild", np.asarray(rebuild_log["step"], dtype=np.int64),
                            {"long_name": "step of each band rebuild"})
    data["rebuild_size"] = ("rebuild", np.asarray(rebuild_log["size"], dtype=np.int64),
                            {"long_name": "active nodes after the rebuild"})
    data["rebuild_seconds"] = ("rebuild", np.asarray(rebuild_log["seconds"], dtype=float),
                               {"long_name": "rebuild wall time", "units": "s"})
    return data
