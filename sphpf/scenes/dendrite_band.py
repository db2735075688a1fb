"""The dendrite scenes with ``narrow_band=on`` (paper section 3, Figs. 7 and 24): the heat
equation on the domain particles everywhere, the phase field only on a band of lattice nodes
of spacing ``narrow_band.spacing`` around the interface.

The five steps of section 3, as the loop below runs them: (1) the band's index sets around
psi's diffuse interface and (2) its active nodes (:mod:`sphpf.discretization.band`); (3) T
at the active nodes by Eq. 34 from the domain particles; (4) psi stepped on the active nodes;
(5) T stepped on the domain particles with the band's latent heat brought back
conservatively (:mod:`sphpf.solvers.band`). The band is rebuilt only when psi in
(tol, 1 - tol) comes within ``rebuild_margin`` of its edge; nodes keep their key (i, j), so a
rebuild builds Eq. 34 rows for the new nodes only.

Recorded beside the full run's records (:mod:`sphpf.scenes.dendrite`): ``band_particles``,
``band_rebuilds`` (cumulative), ``band_margin`` (smallest distance from the 0.5 isocontour to
the band's edge) per record, ``latent_heat_balance`` (the two sides of
``sum_d V_d dT_d = K sum_b V_b dpsi_b``), and at the snapshot times the band's nodes with
psi, in a ragged layout: ``band_x``, ``band_y``, ``band_psi`` over ``band_node``, and per
``band_snapshot`` its ``band_start``, ``band_count``, ``band_t``. Solid fraction and tips are
measured on the band's lattice (its finer resolution), psi and T snapshots on the domain
particles (psi read from the lattice).

Checkpoints and stop requests as the full run's (:class:`sphpf.scenes.schedule.RecordLoop`):
a checkpoint holds the stepper's state (psi on the whole key grid, T with its ghosts, the
step count, the time steps, the latent heat released), the band's index sets (they follow
psi at the last rebuild, not psi now), the nodes that have Eq. 34 rows (rebuilt on resume:
a row depends on its node alone), the records, snapshots, rebuild log and the last good
state; a resumed run equals an uninterrupted one bit for bit, wall-clock seconds aside.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time

import numpy as np
import xarray as xr

from sphpf import ConfigError, NumericalError
from sphpf.config import fail
from sphpf.diagnostics import arm_count, isocontour
from sphpf.discretization import band, band_rows, band_stencil
from sphpf.discretization.build import discretize
from sphpf.io import Checkpoints, pack, unpack
from sphpf.probes import RayProbe
from sphpf.progress import Progress, StopRequests
from sphpf.scenes.band_keys import band_kernel, band_spacing, check_band_keys, check_half_width
from sphpf.scenes.dendrite import (
    DEFAULT_T_END,
    band_on,
    dataset,
    initial_psi,
    model_params,
    scene_spacing,
)
from sphpf.scenes.schedule import RecordLoop, record_schedule, run_time, step_count
from sphpf.solvers.band import BandStepper, band_bounds, psi_dt_bound
from sphpf.solvers.sph_pfm import PSI_RANGE, growth_horizon, step_bounds

log = logging.getLogger(__name__)

#: the band's index sets, checkpointed as ``band.<name>``
BAND_SETS = tuple(f.name for f in dataclasses.fields(band.BandSets))


def validate(config) -> None:
    """The ``narrow_band.*`` keys; a band too narrow for its interface is refused here."""
    nb = config.narrow_band
    if not band_on(config):
        return
    check_band_keys(config)
    psi_safety = nb.psi_dt_safety
    if psi_safety is not None and (isinstance(psi_safety, bool) or not isinstance(
            psi_safety, (int, float)) or not 0 < psi_safety <= 1):
        fail("narrow_band.psi_dt_safety", psi_safety, "null (scene.dt_safety) or in (0, 1]")
    model = config.model
    if nb.fine_heat and model.conductivity_liquid != model.conductivity_solid:
        fail("narrow_band.fine_heat", nb.fine_heat, "false (or narrow_band=off) when "
             "model.conductivity_liquid "
             f"({model.conductivity_liquid:g}) and model.conductivity_solid "
             f"({model.conductivity_solid:g}) differ (U on the band steps one conductivity)")
    width = band.interface_width(config.model.eps_bar)
    spacing = band_spacing(config)
    if spacing > 0.5 * width:
        fail("narrow_band.spacing", spacing, f"at least 2 band nodes per interface width "
             f"(width {width:.4g} = {band.WIDTH_PER_EPS_BAR:.3g} model.eps_bar): <= "
             f"{0.5 * width:.4g}")
    check_half_width(nb, band_kernel(config).h * spacing, width)


def time_steps(config, params, report, bounds) -> tuple[float, float, int]:
    """``(dt_psi, dt, substeps)``: the band's psi step, the heat step and the psi steps in
    it, at the stability bounds (``dt=auto``) or a checked ``dt`` (then one substep)."""
    dt_psi, dt, substeps = band_bounds(report.dt_max, bounds.heat, params,
                                       config.scene.dt_safety, config.narrow_band.psi_dt_safety)
    user_dt = config.dt if config.dt is not None else config.model.dt
    if user_dt != "auto":
        psi_bound = psi_dt_bound(report.dt_max, params)
        if user_dt >= psi_bound or user_dt >= bounds.heat:
            raise ConfigError(f"dt = {user_dt:g} is not allowed: above the stability bound "
                              f"(band psi dt < {psi_bound:.4g}, heat dt "
                              f"< {bounds.heat:.4g}); use dt=auto")
        dt_psi, dt, substeps = float(user_dt), float(user_dt), 1
    return dt_psi, dt, substeps


# the last good state (the last record's): psi on the domain particles, T, its step, psi on
# the key grid and the active nodes; checkpointed as last_<name>
LAST_GOOD = ("psi", "T", "step", "band_psi", "active")


def fine_heat(config, lattice, report, dt_psi: float, diffusivity: float):
    """U on the band (``narrow_band.fine_heat``): ``(sets -> FineHeatSets, heat substeps per
    psi step)`` at the band Laplacian's explicit bound for ``diffusivity`` (``report``:
    the band stencil's), or ``(None, 0)`` when it is off. Both band loops take it."""
    if not config.narrow_band.fine_heat:
        return None, 0
    substeps = max(1, math.ceil(dt_psi * diffusivity /
                                (config.scene.dt_safety * report.dt_max) - 1e-12))
    return (lambda sets: band.fine_heat_sets(lattice, sets)), substeps


def rebuild_band(stepper, lattice, phase, sets, tol, cells, offsets, rows, transfer,
                 rebuild_log, fine=None) -> band.BandSets:
    """The band rebuilt around ``phase`` (psi, or Karma-Rappel's (phi + 1) / 2) from the
    active set ``sets.active``: the new sets, the new nodes' Eq. 34 rows, the stepper's
    band; ``rebuild_log`` gains (step, nodes added, active nodes, seconds). Both band loops
    (this one and :mod:`sphpf.scenes.pfhub_bm3_band`) rebuild through it. ``fine``: with U
    on the band, the function from the sets to their ``band.FineHeatSets``; the new active
    nodes take U from the domain particles."""
    began = time.perf_counter()
    sets = band.band_sets(lattice, phase, tol, previous=sets.active, **cells)
    band.check_reach(lattice, sets, offsets)
    fine_sets = fine(sets) if fine is not None else None
    added = transfer(sets.new) + (transfer(fine_sets.ring) if fine_sets is not None else 0)
    stepper.set_band(sets.active, sets.coefficient, sets.watch, rows,
                     band.ghost_rows(lattice, sets.active), fine_sets)
    if fine_sets is not None:
        stepper.seed_fine(sets.new)
    for key, value in zip(rebuild_log, (stepper.steps, added, len(sets.active),
                                        time.perf_counter() - began), strict=True):
        rebuild_log[key].append(value)
    return sets


def run(config, checkpoints: Checkpoints | None = None) -> xr.Dataset:
    """The scene's result; ``checkpoints`` (optional) saves the loop's state every
    ``output.checkpoint_every`` steps and on a stop request (``save_state`` below: what
    determines every later step, and everything recorded so far), and holds the state to
    resume from, whose time steps are taken as they were (the spectra may differ in their
    last bits)."""
    params = model_params(config)
    nb = config.narrow_band
    clock = time.perf_counter()
    disc = discretize(config, scene_spacing(config))
    build_seconds = time.perf_counter() - clock
    x, n = disc.particles.x, len(disc.particles)
    spacing = band_spacing(config)
    width = band.interface_width(params.eps_bar)
    # wall ghosts two stencil radii deep: a coefficient node past a wall reads one more
    kernel = band_kernel(config)
    lattice = band.make_lattice(disc.domain, spacing, 2.0 * kernel.h)
    clock = time.perf_counter()
    stencil = band_stencil.lattice_stencil(kernel, spacing, lattice.nx, nb.stencil)
    report = band_stencil.stencil_report(stencil)
    if report.growing:
        raise NumericalError(f"the band's lattice Laplacian has modes that grow at any dt "
                             f"(max Re(lambda) = {report.max_real:.3g}): choose another "
                             "kernel (or narrow_band.kernel), kernel.h or kernel.laplacian")
    spectrum = disc.spectrum(growth_horizon(params, run_time(config, DEFAULT_T_END)))
    bounds = step_bounds(disc.ops, params, spectrum)
    if bounds.growing:
        raise NumericalError(f"the Laplacian operator has modes that grow at any dt (max "
                             f"Re(lambda) = {bounds.max_real:.3g}): choose another kernel, "
                             "kernel.h or kernel.laplacian")
    # the band stencil's build and bound, and the domain particles' spectrum check
    spectrum_seconds = time.perf_counter() - clock
    dt_psi, dt, substeps = time_steps(config, params, report, bounds)
    resume = checkpoints.resume if checkpoints is not None else None
    if resume is not None:
        arrays = resume[0]
        dt_psi, dt, substeps = (float(arrays["dt_psi"]), float(arrays["dt"]),
                                int(arrays["substeps"]))
    steps = step_count(config, dt, DEFAULT_T_END)
    # which family builds which operator: with narrow_band.kernel set, kernel= builds T's alone
    log.info("%d domain particles (%s: T), %d ghosts, heat dt < %.4g; band spacing %g, %s %s "
             "stencil of %d (spread %.3g: psi%s), unit-Laplacian dt < %.4g; dt_psi = %.4g x %d "
             "substeps = dt %.4g", n, config.kernel.family, disc.ops.n_points - n, bounds.heat,
             spacing, kernel.family, nb.stencil, len(stencil.offsets), stencil.spread,
             ", U" if nb.fine_heat else "", report.dt_max, dt_psi, substeps, dt)

    lattice_x = lattice.points()
    psi0, centres, theta0 = initial_psi(config, disc.domain, lattice_x)
    cells = dict(half_width_cells=nb.half_width * width / spacing,
                 margin_cells=nb.rebuild_margin * width / spacing, halo_cells=kernel.h)
    # a resumed band is the stored one: the sets are psi's at the last rebuild; sets of
    # psi now are another band (3243 active nodes against 3149, measured) and another run
    sets = band.band_sets(lattice, psi0, nb.tol, **cells) if resume is None else \
        band.BandSets(**{key: arrays[f"band.{key}"] for key in BAND_SETS})
    band.check_reach(lattice, sets, stencil.offsets)
    rows, transfer = band_rows.transfer_rows(lattice, disc)

    # resumed: the rows of every node that had one, in one batch (a row depends on its
    # node's position alone: bit-identical to the rows built rebuild by rebuild, index
    # and weight, checked), so later rebuilds build the same nodes' rows
    transfer(sets.active if resume is None else arrays["rows_nodes"])
    fine, fine_substeps = fine_heat(config, lattice, report, dt_psi, params.conductivity_max)
    fine_sets = fine(sets) if fine is not None else None
    if fine_sets is not None and resume is None:
        transfer(fine_sets.ring)
    stepper = BandStepper(disc.ops, params, psi0, theta0, np.full(n, params.T_melt),
                          disc.particles.volume, stencil, lattice.volume, dt_psi, substeps,
                          band.bilinear_rows(lattice, x), nb.tol, fine_substeps=fine_substeps)
    stepper.fill_walls(lattice.ghost_ids, lattice.ghost_map)  # the seed's psi past a wall
    heat0 = float(disc.particles.volume @ stepper.T[:n])  # T^0's heat (before a restore)
    if resume is not None:
        stepper.restore(arrays)
    stepper.set_band(sets.active, sets.coefficient, sets.watch, rows,
                     band.ghost_rows(lattice, sets.active), fine_sets)
    if fine_sets is not None and resume is None:
        stepper.seed_fine(np.concatenate([sets.active, fine_sets.ring]))
    stepper.update_domain_psi()

    inside = np.flatnonzero(lattice.inside)
    volume_in = lattice.volume[inside]  # solid fraction weighs nodes as the full run does
    # over every key-grid node (those past a wall hold their psi): full stencils at the wall
    probe = RayProbe(disc.domain, lattice_x, spacing, centres[0], params.theta0,
                     params.mode) if config.scene.name == "seed" else None
    wall_distance = disc.domain.distance_to_boundary(x)
    record_steps, snapshot_steps = record_schedule(steps, config.output)

    records = {"step": [], "t": [], "solid_fraction": [], "tip_arm": [], "wall_gap": [],
               "psi_min": [], "psi_max": [], "band_particles": [], "band_rebuilds": [],
               "band_margin": [], "band_solid": [], "latent_released": [],
               "latent_received": [], "elapsed": []}
    snapshots = {"step": [], "psi": [], "T": []}
    band_snaps = {"step": [], "ids": [], "psi": []}
    rebuild_log = {"step": [], "added": [], "size": [], "seconds": []}
    last_good = (stepper.psi_d[:n].copy(), stepper.T[:n].copy(), 0, stepper.psi.copy(),
                 sets.active.copy())
    columns = {"record": records, "snapshot": snapshots, "band_snapshot": band_snaps,
               "rebuild": rebuild_log}
    loop_before = 0.0  # loop seconds of the run this one resumes (elapsed continues)
    if resume is not None:
        for prefix, table in columns.items():
            table.update(unpack(prefix, arrays))
        last_good = tuple(arrays[f"last_{key}"] for key in LAST_GOOD)
        last_good = (*last_good[:2], int(last_good[2]), *last_good[3:])
        loop_before = float(resume[1].get("loop_seconds", 0.0))
        log.info("resumed at step %d of %d", stepper.steps, steps)

    def save_state() -> None:
        state = {**stepper.state(), "rows_nodes": np.flatnonzero(rows.row_of >= 0),
                 **{f"band.{key}": getattr(sets, key) for key in BAND_SETS},
                 **{f"last_{key}": np.asarray(value)
                    for key, value in zip(LAST_GOOD, last_good, strict=True)}}
        for prefix, table in columns.items():
            state.update(pack(prefix, table))
        checkpoints.save(stepper.steps, state, loop_seconds=time.perf_counter() - start)

    def step() -> None:
        nonlocal sets
        stepper.step()
        if stepper.needs_rebuild():
            sets = rebuild_band(stepper, lattice, stepper.psi, sets, nb.tol, cells,
                                stencil.offsets, rows, transfer, rebuild_log, fine)

    progress = Progress(steps)
    start = time.perf_counter() - loop_before
    loop = RecordLoop(stepper, step, checkpoints, save_state, dt, lambda: last_good[2])
    with StopRequests() as stop:
        # a band that cannot be rebuilt (NumericalError) ends the loop: keep what was recorded
        for _ in loop.targets(record_steps, records["step"], stop, errors=(NumericalError,)):
            bad = stepper.first_bad(PSI_RANGE)
            if bad != -1:
                where = (f"band node {bad}, x = {lattice_x[bad].round(4).tolist()}, psi = "
                         f"{stepper.psi[bad]:.4g}" if bad >= 0 else
                         f"particle {-2 - bad}, T = {stepper.T[-2 - bad]:.4g}")
                loop.status = (f"blow-up at step {stepper.steps} (t = {stepper.steps * dt:.5g})"
                               f": {where}; psi must stay in {PSI_RANGE}; the last good state "
                               f"(step {last_good[2]}) is saved")
                log.error(loop.status)
                break
            psi_d = stepper.update_domain_psi().copy()
            T = stepper.T[:n].copy()
            psi_in = stepper.psi[inside]
            tips = probe.tips(stepper.psi) if probe is not None else np.full(0, math.nan)
            solid = psi_d >= 0.5
            records["step"].append(stepper.steps)
            records["t"].append(stepper.steps * dt)
            records["solid_fraction"].append(float(np.clip(psi_in, 0.0, 1.0) @ volume_in /
                                                    volume_in.sum()))
            records["tip_arm"].append(tips)
            records["wall_gap"].append(float(wall_distance[solid].min()) if solid.any()
                                       else math.nan)
            active_psi = stepper.psi[sets.active]
            records["psi_min"].append(float(active_psi.min()))
            records["psi_max"].append(float(active_psi.max()))
            records["band_particles"].append(len(sets.active))
            records["band_rebuilds"].append(len(rebuild_log["step"]))
            records["band_margin"].append(band.band_margin(lattice, stepper.psi, sets))
            records["elapsed"].append(time.perf_counter() - start)
            records["band_solid"].append(float(volume_in @ psi_in))
            records["latent_released"].append(stepper.latent_released)
            records["latent_received"].append(float(disc.particles.volume @ stepper.T[:n]) -
                                              heat0)
            last_good = (psi_d, T, stepper.steps, stepper.psi.copy(), sets.active.copy())
            if stepper.steps in snapshot_steps:
                snapshots["step"].append(stepper.steps)
                snapshots["psi"].append(psi_d)
                snapshots["T"].append(T)
                band_snaps["step"].append(stepper.steps)
                band_snaps["ids"].append(sets.active.copy())
                band_snaps["psi"].append(active_psi.copy())
            progress.update(stepper.steps, stepper.steps * dt,
                            float(np.nanmax(tips)) if len(tips) and np.isfinite(tips).any()
                            else math.nan, records["solid_fraction"][-1])
    progress.close()
    wall = time.perf_counter() - start
    if not snapshots["step"] or snapshots["step"][-1] != last_good[2]:
        snapshots["step"].append(last_good[2])
        snapshots["psi"].append(last_good[0])
        snapshots["T"].append(last_good[1])
        band_snaps["step"].append(last_good[2])
        band_snaps["ids"].append(last_good[4])
        band_snaps["psi"].append(last_good[3][last_good[4]])
    grid_x = lattice.origin[0] + spacing * np.arange(lattice.nx)
    grid_y = lattice.origin[1] + spacing * np.arange(lattice.ny)
    lines = isocontour(last_good[3].reshape(lattice.ny, lattice.nx), grid_x, grid_y)
    contour = np.vstack([np.vstack([line, [np.nan, np.nan]]) for line in lines])[:-1] \
        if lines else np.empty((0, 2))
    arms = arm_count(contour[np.isfinite(contour[:, 0])], tuple(centres[0])) \
        if config.scene.name == "seed" and len(contour) else -1
    ds = dataset({k: records[k] for k in ("step", "t", "solid_fraction", "tip_arm",
                                          "wall_gap", "psi_min", "psi_max")},
                 snapshots, contour, x, disc.particles.volume, dt, centres)
    ds = ds.assign(band_dataset(records, band_snaps, rebuild_log, lattice_x, dt))
    rebuild_seconds = float(sum(rebuild_log["seconds"]))
    ds.attrs.update({"status": loop.status, "arm_count": int(arms),
                     "steps": int(last_good[2]),
                     "steps_per_second": float(last_good[2] / wall) if wall > 0 else 0.0,
                     "dt_bound": float(bounds.heat), "solver": "sph_pfm",
                     "narrow_band": "on", "band_spacing": float(spacing),
                     "band_dt_psi": float(dt_psi), "band_substeps": int(substeps),
                     "band_psi_dt_bound": float(psi_dt_bound(report.dt_max, params)),
                     "band_stencil_size": int(len(stencil.offsets)), "band_stencil": nb.stencil,
                     "band_kernel": kernel.family,
                     "band_stencil_gamma": float(stencil.gamma),
                     "band_stencil_spread": float(stencil.spread),
                     "band_rebuild_seconds": rebuild_seconds,
                     "band_rows_built": int(rows.count),
                     "band_rows_seconds": float(rows.built_seconds),
                     "fine_heat": "on" if nb.fine_heat else "off",
                     "fine_heat_substeps": int(fine_substeps),
                     "loop_seconds": float(wall), "build_seconds": build_seconds,
                     "spectrum_seconds": spectrum_seconds,
                     "growth_screen": float(spectrum.resolution),
                     **disc.refit_attrs(config.kernel.gamma)})
    log.info("band: %d rebuilds (%.2f s), %d Eq. 34 rows built, %d steps in %.1f s",
             len(rebuild_log["step"]), rebuild_seconds, rows.count, last_good[2], wall)
    return ds


def band_dataset(records, snaps, rebuild_log, lattice_x, dt) -> dict:
    """The band's records and its ragged snapshots (module docstring)."""
    unit = {"units": "1"}
    counts = np.array([len(ids) for ids in snaps["ids"]], dtype=np.int64)
    ids = np.concatenate(snaps["ids"]) if snaps["ids"] else np.zeros(0, np.int64)
    return {
        "band_particles": ("time", np.asarray(records["band_particles"]),
                           {"long_name": "active narrow-band nodes"}),
        "band_rebuilds": ("time", np.asarray(records["band_rebuilds"]),
                          {"long_name": "band rebuilds so far (cumulative)"}),
        "band_margin": ("time", np.asarray(records["band_margin"]),
                        {"long_name": "smallest distance from the psi = 0.5 isocontour to the "
                                      "band's edge", **unit}),
        "band_solid": ("time", np.asarray(records["band_solid"]),
                       {"long_name": "sum_b V_b psi_b over the lattice nodes in the domain "
                                     "(unclipped: latent_released is K times its gain)", **unit}),
        "latent_released": ("time", np.asarray(records["latent_released"]),
                            {"long_name": "K sum_b V_b (psi_b - psi_b^0), latent heat released "
                                          "on the band", **unit}),
        "heat_gained": ("time", np.asarray(records["latent_received"]),
                        {"long_name": "sum_d V_d (T_d - T_d^0) on the domain particles "
                                      "(latent heat plus the heat operator's drift)", **unit}),
        "elapsed": ("time", np.asarray(records["elapsed"]),
                    {"long_name": "wall time of the time loop so far (records included)",
                     "units": "s"}),
        "band_start": ("band_snapshot", np.r_[0, np.cumsum(counts)[:-1]].astype(np.int64),
                       {"long_name": "first band_node of each band snapshot"}),
        "band_count": ("band_snapshot", counts, {"long_name": "band nodes of each snapshot"}),
        "band_t": ("band_snapshot", np.asarray(snaps["step"]) * dt,
                   {"long_name": "time of each band snapshot", **unit}),
        "band_x": ("band_node", lattice_x[ids, 0], {"long_name": "band node x", **unit}),
        "band_y": ("band_node", lattice_x[ids, 1], {"long_name": "band node y", **unit}),
        "band_psi": ("band_node", np.concatenate(snaps["psi"]) if snaps["psi"] else
                     np.zeros(0), {"long_name": "psi at the band nodes", **unit}),
        "rebuild_step": ("rebuild", np.asarray(rebuild_log["step"], dtype=np.int64),
                         {"long_name": "step of each band rebuild"}),
        "rebuild_added": ("rebuild", np.asarray(rebuild_log["added"], dtype=np.int64),
                          {"long_name": "nodes whose Eq. 34 rows were built"}),
        "rebuild_size": ("rebuild", np.asarray(rebuild_log["size"], dtype=np.int64),
                         {"long_name": "active nodes after the rebuild"}),
        "rebuild_seconds": ("rebuild", np.asarray(rebuild_log["seconds"], dtype=float),
                            {"long_name": "rebuild wall time", "units": "s"}),
    }
