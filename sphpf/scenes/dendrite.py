"""Scenes ``seed``, ``multi_seed`` and ``planar``: Kobayashi's dendritic solidification of a
pure undercooled melt (paper sections 4.2-4.4), by the particle solver (``solver=sph_pfm``,
Eqs. 37-38) or the finite-difference baseline (``solver=fd``, square domains only).

The three scenes differ only in their initial phase field (melt at ``T = 1 - undercooling``
everywhere): one circular seed, ``count`` seeds with their own orientation (random from
``seed``; each particle takes the orientation of its nearest seed, paper Figs. 26-30), or a
planar front with small random perturbations (Fig. 31). Defaults: psi at 2 eps_bar (0.02,
the paper's; :func:`scene_spacing`: on every particle or FD cell, or on the band), t_end 0.2.

Recorded every ``output.every`` steps: ``t``, ``solid_fraction``, ``tip_distance`` (single
seed: the largest distance from the centre at which psi = 0.5 along each preferred growth
direction theta0 + 2 pi k / mode, by meshfree interpolation along rays, Eq. 34),
``tip_distance_arm(time, arm)``, ``tip_velocity``, ``wall_gap``; ``output.snapshots`` copies
of psi and T on the domain particles; and the final 0.5-isocontour. A blow-up (NaN, psi
outside [-0.1, 1.1]) stops the run: the result keeps everything up to the last good record
and names the step and the place.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from dataclasses import dataclass

import numpy as np
import xarray as xr

from sphpf import ConfigError, RunInterrupted
from sphpf.diagnostics import arm_count, solid_fraction
from sphpf.discretization.build import discretize
from sphpf.discretization.components import build_domain, check_domain
from sphpf.io import Checkpoints, pack, unpack
from sphpf.models.kobayashi import T_EQ, KobayashiParams
from sphpf.probes import RayProbe, final_contour
from sphpf.progress import Progress, StopRequests
from sphpf.scenes.schedule import RecordLoop, record_schedule, run_time, step_count
from sphpf.scenes.seeding import check_initial_solid, initial_psi
from sphpf.solvers import fd, fd_loop
from sphpf.solvers.sph_pfm import PSI_RANGE, Stepper, choose_dt, growth_horizon, step_bounds

log = logging.getLogger(__name__)

DEFAULT_T_END = 0.2  # the paper's section 4.3 comparison time
# default particle (and FD grid) spacing: this many per eps_bar, 0.02 at the paper's
# eps_bar = 0.01; coarser spacings under-resolve the interface (at 0.04 the two
# discretizations' tips differ by 25 %)
SPACING_PER_EPS_BAR = 2.0
# with the band the domain particles carry T alone, this many band spacings apart (band 0.02
# on particles 0.04: within 1.3 % of the full run at 0.02, README "Narrow band")
DOMAIN_PER_BAND_SPACING = 2.0


def band_on(config) -> bool:
    """``narrow_band.enabled`` with ``solver=sph_pfm`` (``solver=fd`` takes no band)."""
    return bool(config.narrow_band.enabled) and config.solver.name == "sph_pfm"


def scene_spacing(config) -> float:
    """``particles.spacing``; if null 2 eps_bar, with the band 2 x (narrow_band.spacing or that)."""
    if config.particles.spacing:
        return config.particles.spacing
    resolution = SPACING_PER_EPS_BAR * config.model.eps_bar
    if band_on(config):
        return DOMAIN_PER_BAND_SPACING * (config.narrow_band.spacing or resolution)
    return resolution


@dataclass
class SeedScene:
    name: str = "seed"
    radius: float = 0.1  # seed radius
    centre: list | None = None  # seed centre; null: the domain's centre
    width: float = 0.0  # initial interface width (0: sharp; >0: tanh profile of that width)
    dt_safety: float = 0.9  # dt=auto takes this fraction of the explicit bound


@dataclass
class MultiSeedScene:
    name: str = "multi_seed"
    count: int = 7  # number of seeds (the paper's Fig. 30)
    radius: float = 0.1  # seed radius
    min_gap: float = 0.5  # smallest distance between seed centres and from the walls
    seed: int = 0  # random positions and orientations (conf: ${seed})
    centres: list | None = None  # explicit centres [[x, y], ...] (count, min_gap unused)
    width: float = 0.0
    dt_safety: float = 0.9


@dataclass
class PlanarScene:
    name: str = "planar"
    height: float = 0.3  # mean front position above the domain's bottom
    amplitude: float = 0.02  # random perturbation amplitude of the front
    modes: int = 12  # perturbation: random Fourier modes along the front
    seed: int = 0
    width: float = 0.0
    dt_safety: float = 0.9


SCHEMAS = {"seed": SeedScene, "multi_seed": MultiSeedScene, "planar": PlanarScene}


def validate(config) -> None:
    # the geometry's own parameters first, named geometry.<key>, and the particle count
    domain = check_domain(config, scene_spacing(config))
    scene = config.scene
    positive = ("height",) if scene.name == "planar" else ("radius",)
    for key in positive:
        if not getattr(scene, key) > 0:
            raise ConfigError(f"scene.{key} = {getattr(scene, key)!r} is not allowed: must be > 0")
    for key in ("width",) + (("amplitude",) if scene.name == "planar" else ()):
        if not getattr(scene, key) >= 0:
            raise ConfigError(f"scene.{key} = {getattr(scene, key)!r} is not allowed: must be "
                              ">= 0")
    if scene.name == "multi_seed" and scene.centres is not None:
        try:
            centres = np.asarray(scene.centres, dtype=float)
        except (TypeError, ValueError):
            centres = np.empty(0)
        if centres.ndim != 2 or centres.shape[1] != 2 or len(centres) < 1:
            raise ConfigError(f"scene.centres = {scene.centres!r} is not allowed: a list of "
                              "[x, y] pairs")
    if scene.name == "multi_seed" and scene.count < 1:
        raise ConfigError(f"scene.count = {scene.count!r} is not allowed: at least 1 seed")
    if not 0 < scene.dt_safety <= 1:
        raise ConfigError(f"scene.dt_safety = {scene.dt_safety!r} is not allowed: in (0, 1]")
    if config.geometry.name == "bar":
        raise ConfigError(f"geometry = 'bar' is not allowed for scene={scene.name} (a 2D scene)")
    if config.solver.name not in ("sph_pfm", "fd"):
        raise ConfigError(f"solver = {config.solver.name!r} is not allowed: one of "
                          "['sph_pfm', 'fd']")
    if config.solver.name == "fd" and config.geometry.name != "square":
        raise ConfigError(f"solver=fd runs on geometry=square only, not {config.geometry.name!r}")
    if config.model.name != "kobayashi":
        raise ConfigError(f"model = {config.model.name!r} is not allowed for scene="
                          f"{scene.name}: its solvers step Kobayashi's model (model=kobayashi)")
    model_params(config)  # the model's ranges, named as model.<key>
    check_initial_solid(config, domain)


def model_params(config) -> KobayashiParams:
    """The model's parameters (``model.*``, theta0 in degrees) as KobayashiParams (radians)."""
    values = {f.name: getattr(config.model, f.name) for f in dataclasses.fields(KobayashiParams)}
    values["theta0"] = math.radians(values["theta0"])
    try:
        return KobayashiParams(**values)
    except ConfigError as err:
        raise ConfigError(str(err).replace("KobayashiParams.", "model.")) from err


# --------------------------------------------------------------------------- the run


def time_step(config, bounds) -> tuple[float, int]:
    """The phase-field step and the heat substeps inside it (``solver.heat_substeps``)."""
    dt = config.dt if config.dt is not None else config.model.dt
    substeps = config.solver.heat_substeps
    if substeps == "auto":
        substeps = bounds.substeps_for(dt)
    return choose_dt(dt, bounds, config.scene.dt_safety, substeps), substeps


def run(config, checkpoints: Checkpoints | None = None) -> xr.Dataset:
    """The scene's result; ``checkpoints`` (optional) saves the loop's state every
    ``output.checkpoint_every`` steps and on a stop request, and holds the state to resume
    from (whose dt is taken as it was: the spectrum check may differ in its last bits)."""
    if config.solver.name == "fd":
        return run_fd(config, build_domain(config), checkpoints)
    params = model_params(config)
    clock = time.perf_counter()
    disc = discretize(config, scene_spacing(config))
    build_seconds = time.perf_counter() - clock
    x, n = disc.particles.x, len(disc.particles)
    psi0, centres, theta0 = initial_psi(config, disc.domain, x)
    spectrum = disc.spectrum(growth_horizon(params, run_time(config, DEFAULT_T_END)))
    bounds = step_bounds(disc.ops, params, spectrum)
    spectrum_seconds = time.perf_counter() - clock - build_seconds
    log.info("%d particles, %d ghosts; %s", n, disc.ops.n_points - n, bounds.describe())
    resume = checkpoints.resume if checkpoints is not None else None
    dt, substeps = time_step(config, bounds)
    if resume is not None:  # the checkpoint's dt (the same config: the same substeps)
        dt = float(resume[0]["dt"])
    log.info("dt = %.4g with %d heat substeps of %.4g", dt, substeps, dt / substeps)
    steps = step_count(config, dt, DEFAULT_T_END)
    stepper = Stepper(disc.ops, params, psi0, np.full(n, T_EQ - params.undercooling), dt,
                      theta0, substeps, config.solver.weights,
                      config.solver.bulk_tolerance)
    probe = RayProbe(disc.domain, x, disc.particles.spacing, centres[0], params.theta0,
                     params.mode) if config.scene.name == "seed" else None
    wall_distance = disc.domain.distance_to_boundary(x)
    record_steps, snapshot_steps = record_schedule(steps, config.output)

    records = {"step": [], "t": [], "solid_fraction": [], "tip_arm": [], "wall_gap": [],
               "psi_min": [], "psi_max": []}
    snapshots = {"step": [], "psi": [], "T": []}
    last_good = (stepper.psi[:n].copy(), stepper.T[:n].copy(), 0)
    if resume is not None:
        arrays = resume[0]
        stepper.restore(arrays)
        records.update(unpack("record", arrays))
        snapshots.update(unpack("snapshot", arrays))
        last_good = (arrays["last_psi"], arrays["last_T"], int(arrays["last_step"]))
        log.info("resumed at step %d of %d", stepper.steps, steps)

    def save_state() -> None:
        checkpoints.save(stepper.steps, {
            **stepper.state(), **pack("record", records), **pack("snapshot", snapshots),
            "last_psi": last_good[0], "last_T": last_good[1], "last_step": np.array(last_good[2]),
        })

    progress = Progress(steps)
    start = time.perf_counter()
    loop = RecordLoop(stepper, stepper.step, checkpoints, save_state, dt,
                      lambda: last_good[2])
    with StopRequests() as stop:
        for _ in loop.targets(record_steps, records["step"], stop):
            bad = stepper.first_bad_particle()
            if bad >= 0:
                loop.status = (f"blow-up at step {stepper.steps} (t = {stepper.steps * dt:.5g}): "
                               f"psi = {stepper.psi[bad]:.4g}, T = {stepper.T[bad]:.4g} at "
                               f"particle {bad}, x = {x[bad].round(4).tolist()}; psi must stay "
                               f"in {PSI_RANGE}; the last good state (step {last_good[2]}) is "
                               "saved")
                log.error(loop.status)
                break
            psi, T = stepper.psi[:n], stepper.T[:n]
            tips = probe.tips(psi) if probe is not None else np.full(0, math.nan)
            solid = psi >= 0.5
            records["step"].append(stepper.steps)
            records["t"].append(stepper.steps * dt)
            records["solid_fraction"].append(solid_fraction(psi, disc.particles.volume))
            records["tip_arm"].append(tips)
            records["wall_gap"].append(float(wall_distance[solid].min()) if solid.any()
                                       else math.nan)
            records["psi_min"].append(float(psi.min()))
            records["psi_max"].append(float(psi.max()))
            last_good = (psi.copy(), T.copy(), stepper.steps)
            if stepper.steps in snapshot_steps:
                snapshots["step"].append(stepper.steps)
                snapshots["psi"].append(psi.copy())
                snapshots["T"].append(T.copy())
            progress.update(stepper.steps, stepper.steps * dt,
                            float(np.nanmax(tips)) if len(tips) and np.isfinite(tips).any()
                            else math.nan, records["solid_fraction"][-1])
    progress.close()
    wall = time.perf_counter() - start
    if not snapshots["step"] or snapshots["step"][-1] != last_good[2]:
        snapshots["step"].append(last_good[2])
        snapshots["psi"].append(last_good[0])
        snapshots["T"].append(last_good[1])
    contour = final_contour(x, last_good[0], disc.domain, disc.particles.spacing)
    arms = arm_count(contour[np.isfinite(contour[:, 0])], tuple(centres[0])) \
        if config.scene.name == "seed" and len(contour) else -1
    ds = dataset(records, snapshots, contour, x, disc.particles.volume, dt, centres)
    ds = ds.assign(walls(disc.domain))
    ds.attrs.update({"status": loop.status, "arm_count": int(arms),
                     "steps": int(last_good[2]),
                     "steps_per_second": float(last_good[2] / wall) if wall > 0 else 0.0,
                     "dt_bound": float(bounds.limit(substeps)), "solver": "sph_pfm",
                     "heat_substeps": int(substeps), "weights": config.solver.weights,
                     "bulk_tolerance": float(config.solver.bulk_tolerance),
                     "build_seconds": build_seconds, "spectrum_seconds": spectrum_seconds,
                     "growth_screen": float(spectrum.resolution), "loop_seconds": wall,
                     **disc.refit_attrs(config.kernel.gamma)})
    return ds


def dataset(records, snapshots, contour, x, volume, dt, centres) -> xr.Dataset:
    """The result: per-record diagnostics, snapshots on the nodes, the final contour."""
    t = np.asarray(records["t"])
    tip_arm = np.array(records["tip_arm"]) if len(records["tip_arm"]) else np.zeros((0, 0))
    tip = np.nanmax(tip_arm, axis=1) if tip_arm.size and np.isfinite(tip_arm).any() \
        else np.full(len(t), np.nan)
    velocity = np.gradient(tip, t) if len(t) > 1 and np.isfinite(tip).all() else \
        np.full(len(t), np.nan)
    unit = {"units": "1"}
    return xr.Dataset(
        {
            "solid_fraction": ("time", np.asarray(records["solid_fraction"]),
                               {"long_name": "volume fraction with psi clipped to [0, 1]", **unit}),
            "tip_distance": ("time", tip, {"long_name": "largest tip distance from the seed "
                                                         "centre over the arms", **unit}),
            "tip_distance_arm": (("time", "arm"), tip_arm,
                                 {"long_name": "tip distance along theta0 + 2 pi k / mode",
                                  **unit}),
            "tip_velocity": ("time", velocity, {"long_name": "d tip_distance / dt", **unit}),
            "wall_gap": ("time", np.asarray(records["wall_gap"]),
                         {"long_name": "smallest distance of psi >= 0.5 to a wall", **unit}),
            "psi_min": ("time", np.asarray(records["psi_min"]), {"long_name": "min psi", **unit}),
            "psi_max": ("time", np.asarray(records["psi_max"]), {"long_name": "max psi", **unit}),
            "step": ("time", np.asarray(records["step"]), {"long_name": "time step index"}),
            "psi": (("snapshot", "node"), np.array(snapshots["psi"]),
                    {"long_name": "phase field (1 solid, 0 liquid)", **unit}),
            "T": (("snapshot", "node"), np.array(snapshots["T"]),
                  {"long_name": "temperature (T_eq = 1)", **unit}),
            "t_snapshot": ("snapshot", np.asarray(snapshots["step"]) * dt,
                           {"long_name": "time of each snapshot", **unit}),
            "volume": ("node", volume, {"long_name": "particle area", **unit}),
            "contour_x": ("contour_point", contour[:, 0],
                          {"long_name": "final psi = 0.5 isocontour, x (NaN between lines)",
                           **unit}),
            "contour_y": ("contour_point", contour[:, 1],
                          {"long_name": "final psi = 0.5 isocontour, y", **unit}),
            "seed_x": ("seed", centres[:, 0] if len(centres) else np.empty(0), unit),
            "seed_y": ("seed", centres[:, 1] if len(centres) else np.empty(0), unit),
            "dt": ((), float(dt), {"long_name": "time step", **unit}),
        },
        coords={
            "t": ("time", t, {"long_name": "time", **unit}),
            "x": ("node", x[:, 0], {"long_name": "x", **unit}),
            "y": ("node", x[:, 1], {"long_name": "y", **unit}),
        },
    )


def walls(domain) -> dict:
    """The domain's boundary loops as ``wall_x``, ``wall_y`` (NaN between loops), so that
    figures and readers of the file alone can draw the walls and blank holes and cavities."""
    loops = [np.vstack([loop, [np.nan, np.nan]]) for loop in domain.boundary]
    points = np.vstack(loops)[:-1] if loops else np.empty((0, 2))
    unit = {"units": "1"}
    return {"wall_x": ("wall_point", points[:, 0], {"long_name": "boundary loops, x (NaN "
                                                                "between loops)", **unit}),
            "wall_y": ("wall_point", points[:, 1], {"long_name": "boundary loops, y", **unit})}


def run_fd(config, domain, checkpoints: Checkpoints | None = None) -> xr.Dataset:
    """``solver=fd``: the same scene on a cell-centred grid of spacing particles.spacing."""
    params = model_params(config)
    spacing = scene_spacing(config)
    (x0, y0), (x1, y1) = domain.bbox
    nx, ny = int(round((x1 - x0) / spacing)), int(round((y1 - y0) / spacing))
    grid = fd.Grid(nx, ny, spacing, x0, y0)
    X, Y = np.meshgrid(grid.x, grid.y)
    cells = np.column_stack([X.ravel(), Y.ravel()])
    psi0, centres, theta0 = initial_psi(config, domain, cells)
    if np.ptp(theta0) > 0:
        raise ConfigError("solver=fd has one orientation (model.theta0): scene=multi_seed "
                          "with its own orientation per seed needs solver=sph_pfm")
    limits = fd.stable_dt(params, spacing, config.solver.laplacian)
    dt = config.dt if config.dt is not None else config.model.dt
    dt = config.scene.dt_safety * limits["dt_max"] if dt == "auto" else float(dt)
    if checkpoints is not None and checkpoints.resume is not None:
        dt = float(checkpoints.resume[0]["dt"])
    steps = step_count(config, dt, DEFAULT_T_END)
    centre = tuple(centres[0]) if config.scene.name == "seed" else None
    try:
        result = fd_loop.run_fd(params, nx, ny, spacing, dt, steps, config.solver.laplacian,
                           config.output.every, x0=x0, y0=y0, psi0=psi0.reshape(ny, nx),
                           centre=centre, checkpoints=checkpoints)
        status = "completed"
    except (fd.BlowUpError, RunInterrupted) as err:
        result, status = err.result, f"{err}; the last good state is saved"
    except ConfigError as err:
        raise ConfigError(str(err).replace("take dt <", "use dt=auto or dt <")) from err
    records = {"step": result.steps, "t": result.time, "solid_fraction": result.solid_fraction,
               "tip_arm": result.tip_arms, "wall_gap": result.wall_gap,
               "psi_min": result.psi_min, "psi_max": result.psi_max}
    snapshots = {"step": [int(result.steps[-1])], "psi": [result.psi.ravel()],
                 "T": [result.T.ravel()]}
    contour = final_contour(cells, result.psi.ravel(), domain, spacing)
    arms = int(result.arm_count[-1]) if len(result.arm_count) else -1

    ds = dataset(records, snapshots, contour, cells, np.full(len(cells), spacing**2), dt,
                 centres)
    ds = ds.assign(walls(domain))
    ds.attrs.update({"status": status, "arm_count": arms, "steps": int(result.steps[-1]),
                     "steps_per_second": float(result.steps[-1] / max(result.wall_time_s, 1e-9)),
                     "dt_bound": float(limits["dt_max"]), "solver": "fd",
                     "loop_seconds": float(result.wall_time_s),
                     "fd_laplacian": int(config.solver.laplacian)})
    return ds
