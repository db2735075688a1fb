"""Scene ``pfhub_bm3``: PFHub benchmark 3, dendritic growth of a pure undercooled melt in the
Karma-Rappel model (:mod:`sphpf.models.karma_rappel`; usnistgov/pfhub,
``benchmarks/benchmark3.ipynb``), by the particle solver (``solver=sph_pfm``) or the FD
baseline (``solver=fd``, e.g. ``+method=fd9``).

The benchmark: one quarter of a solid seed of radius ``scene.radius`` (8) centred on the
lower-left corner (0, 0) of the square ``[0, L]^2`` (``geometry.length``, 960), phi = 0 on
the circle with the equilibrium profile ``phi = tanh((R - r) / (sqrt 2 W0))`` (a diffuse
interface of width W0), ``U = Delta`` (``model.undercooling``, -0.3) everywhere, no flux on
every side (ghost particles, mirrored cells), to ``t = 1500`` (``t_end``; a reduced case is
``geometry.length=48 t_end=100``). The whole square is discretized here; with
``narrow_band=on`` phi lives on a band of lattice nodes and U on coarser particles
(:mod:`sphpf.scenes.pfhub_bm3_band`, dispatched in :mod:`sphpf.scenes`).

Recorded every ``output.every`` steps (PFHub's quantities): ``solid_area``
``int (phi + 1) / 2 dV`` (PFHub calls it the "solid fraction") and ``solid_fraction``, its
ratio to the domain's area; ``free_energy`` (KR5), ``int [W(n)^2 |grad phi|^2 / 2 + f_chem]
dV`` with the solver's own gradient (particles: Eq. 19 with ghosts; FD: central differences
with mirrored cells); the tip position along ``y = 0``, the last crossing of ``phi = 0``
(``tip_phi0``) and of ``phi = 0.5`` (``tip_phi05``, PFHub's tip); at the end the
``phi = 0`` contour (ordered lines, NaN between lines), the final fields, and the run's
wall time and peak memory.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import platform
import resource
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import xarray as xr

from sphpf import ConfigError
from sphpf.diagnostics import isocontour, last_crossing, scattered_on_grid
from sphpf.discretization.build import discretize
from sphpf.discretization.components import check_domain
from sphpf.models import karma_rappel
from sphpf.models.karma_rappel import KarmaRappelParams
from sphpf.progress import Progress
from sphpf.scenes.dendrite import time_step, walls
from sphpf.scenes.schedule import record_schedule, run_time, step_count
from sphpf.solvers import fd
from sphpf.solvers.sph_pfm import Stepper, growth_horizon, step_bounds

log = logging.getLogger(__name__)

DEFAULT_T_END = 1500.0  # PFHub: "All solutions should be run to at least t = 1500"
# default particle (and FD grid) spacing, in W0: about 10 points across the 4-5 W0 wide
# interface (-0.9 < phi < 0.9)
SPACING_PER_W0 = 0.4
LEVELS = {"tip_phi0": 0.0, "tip_phi05": 0.5}


@dataclass
class PfhubBm3Scene:
    name: str = "pfhub_bm3"
    radius: float = 8.0  # seed radius R (phi = 0 on it), centred on the corner (0, 0)
    dt_safety: float = 0.9  # dt=auto takes this fraction of the explicit bound


def scene_spacing(config) -> float:
    """``particles.spacing``, or 0.4 W0 when it is null."""
    return config.particles.spacing or SPACING_PER_W0 * config.model.W0


def model_params(config) -> KarmaRappelParams:
    """``model.*`` (theta0 in degrees) as KarmaRappelParams (radians), errors named
    ``model.<key>``."""
    values = {f.name: getattr(config.model, f.name)
              for f in dataclasses.fields(KarmaRappelParams)}
    values["theta0"] = math.radians(values["theta0"])
    try:
        return KarmaRappelParams(**values)
    except ConfigError as err:
        raise ConfigError(str(err).replace("KarmaRappelParams.", "model.")) from err


def validate(config) -> None:
    scene = config.scene
    if config.model.name != "karma_rappel":
        raise ConfigError(f"model = {config.model.name!r} is not allowed for "
                          f"scene={scene.name}: the benchmark is the Karma-Rappel model "
                          "(model=karma_rappel)")
    if config.geometry.name != "square":
        raise ConfigError(f"geometry = {config.geometry.name!r} is not allowed for "
                          f"scene={scene.name}: the benchmark's domain is a square "
                          "(geometry=square)")
    if list(config.geometry.origin) != [0.0, 0.0]:
        raise ConfigError(f"geometry.origin = {list(config.geometry.origin)!r} is not allowed "
                          f"for scene={scene.name}: the seed sits on the corner (0, 0), so "
                          "[0, 0]")
    if config.solver.name not in ("sph_pfm", "fd"):
        raise ConfigError(f"solver = {config.solver.name!r} is not allowed: one of "
                          "['sph_pfm', 'fd']")
    if not (isinstance(scene.radius, (int, float)) and 0 < scene.radius
            < 0.5 * config.geometry.length):
        raise ConfigError(f"scene.radius = {scene.radius!r} is not allowed: in (0, "
                          f"geometry.length / 2 = {0.5 * config.geometry.length:g})")
    if not 0 < scene.dt_safety <= 1:
        raise ConfigError(f"scene.dt_safety = {scene.dt_safety!r} is not allowed: in (0, 1]")
    check_domain(config, scene_spacing(config))
    model_params(config)


def initial_phi(points: np.ndarray, radius: float, W0: float) -> np.ndarray:
    """The quarter seed at the corner: ``tanh((R - r) / (sqrt 2 W0))``, phi = 0 at r = R."""
    return np.tanh((radius - np.hypot(points[:, 0], points[:, 1])) / (math.sqrt(2.0) * W0))


def pfhub_measures(phi, U, phi_x, phi_y, volume, params: KarmaRappelParams) -> dict:
    """Solid area ``int (phi + 1) / 2``, and F (KR5) by the quadrature ``volume``."""
    density = karma_rappel.free_energy_density(phi, U, phi_x, phi_y, params)
    return {"solid_area": float(np.sum(0.5 * (phi + 1.0) * volume)),
            "free_energy": float(np.sum(density * volume))}


def tips(r: np.ndarray, phi_axis: np.ndarray) -> dict:
    """The last crossing along y = 0 of each of :data:`LEVELS`."""
    return {key: last_crossing(r, phi_axis, level) for key, level in LEVELS.items()}


def zero_contour(values: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The phi = 0 lines of a grid field as vertices, NaN rows between lines, longest first
    (the benchmark's contour; contourpy orders each line's vertices along it)."""
    lines = sorted(isocontour(values, x, y, 0.0), key=len, reverse=True)
    if not lines:
        return np.empty((0, 2))
    return np.vstack([np.vstack([line, [np.nan, np.nan]]) for line in lines])[:-1]


# --------------------------------------------------------------------------- the solvers


class _Particles:
    """The particle solver with the benchmark's measurements."""

    solver = "sph_pfm"

    def __init__(self, config, params):
        clock = time.perf_counter()
        disc = discretize(config, scene_spacing(config))
        self.x, n = disc.particles.x, len(disc.particles)
        self.volume = disc.particles.volume
        horizon = growth_horizon(params, run_time(config, DEFAULT_T_END))
        bounds = step_bounds(disc.ops, params, disc.spectrum(horizon))
        self.dt, self.substeps = time_step(config, bounds)
        self.dt_bound = float(bounds.limit(self.substeps))
        self.stepper = Stepper(disc.ops, params, initial_phi(self.x, config.scene.radius,
                                                             params.W0),
                               np.full(n, params.undercooling), self.dt, None, self.substeps,
                               config.solver.weights, config.solver.bulk_tolerance)
        ops = disc.ops
        shape = (n, ops.n_points)
        # Eq. 19 as sparse products: grad f_i = sum_j f_j dN_ij - f_i sum_j dN_ij
        self.gradient = [sp.csr_matrix((w, ops.indices, ops.indptr), shape=shape)
                         for w in (ops.dNdx, ops.dNdy)]
        self.row_sums = [np.asarray(g.sum(axis=1)).ravel() for g in self.gradient]
        on_axis = np.flatnonzero(np.abs(self.x[:, 1]) < 1e-6 * disc.particles.spacing)
        self.axis = on_axis[np.argsort(self.x[on_axis, 0])]
        self.spacing, self.domain = disc.particles.spacing, disc.domain
        self.attrs = {"build_seconds": time.perf_counter() - clock,
                      "heat_substeps": int(self.substeps), "particles": int(n)}

    @property
    def steps(self) -> int:
        return self.stepper.steps

    def step(self) -> None:
        self.stepper.step()

    def fields(self):
        n = len(self.x)
        return self.stepper.psi[:n], self.stepper.T[:n]

    def measure(self) -> dict:
        phi_all = self.stepper.psi  # domain and ghost values
        phi, U = self.fields()
        grad = [g @ phi_all - s * phi for g, s in zip(self.gradient, self.row_sums,
                                                       strict=True)]
        return {**pfhub_measures(phi, U, *grad, self.volume, self.stepper.params),
                **tips(self.x[self.axis, 0], phi[self.axis])}

    def contour(self) -> np.ndarray:
        (x0, y0), (x1, y1) = self.domain.bbox
        gx = np.arange(x0, x1 + 1e-12, 0.5 * self.spacing)
        gy = np.arange(y0, y1 + 1e-12, 0.5 * self.spacing)
        values = scattered_on_grid(self.x, self.fields()[0], gx, gy)
        return zero_contour(np.nan_to_num(values, nan=-1.0), gx, gy)  # outside: liquid

    def bad(self) -> str | None:
        i = self.stepper.first_bad_particle()
        if i < 0:
            return None
        return (f"phi = {self.stepper.psi[i]:.4g}, U = {self.stepper.T[i]:.4g} at particle {i}, "
                f"x = {self.x[i].round(4).tolist()}; phi must stay in {karma_rappel.PHI_RANGE}")


class _Grid:
    """The FD baseline on cell centres of spacing ``particles.spacing``."""

    solver = "fd"

    def __init__(self, config, params):
        self.params, self.laplacian = params, config.solver.laplacian
        self.dx = scene_spacing(config)
        cells = int(round(config.geometry.length / self.dx))
        self.grid = fd.Grid(cells, cells, self.dx)
        X, Y = np.meshgrid(self.grid.x, self.grid.y)
        self.x = np.column_stack([X.ravel(), Y.ravel()])
        phi0 = initial_phi(self.x, config.scene.radius, params.W0).reshape(cells, cells)
        self.state = fd.new_state(phi0, np.full((cells, cells), params.undercooling))
        limits = fd.stable_dt(params, self.dx, self.laplacian)
        dt = config.dt if config.dt is not None else config.model.dt
        self.dt = config.scene.dt_safety * limits["dt_max"] if dt == "auto" else float(dt)
        try:
            fd.check_dt(params, self.dx, self.dt, self.laplacian)
        except ConfigError as err:
            raise ConfigError(str(err).replace("take dt <", "use dt=auto or dt <")) from err
        self.dt_bound = float(limits["dt_max"])
        self.volume = np.full(len(self.x), self.dx**2)
        self.attrs = {"fd_laplacian": int(self.laplacian), "cells": int(cells * cells)}

    @property
    def steps(self) -> int:
        return self.state.step

    def step(self) -> None:
        fd.step(self.state, self.params, self.dx, self.dt, self.laplacian)

    def fields(self):
        return self.state.psi_interior.ravel(), self.state.T_interior.ravel()

    def measure(self) -> dict:
        psi = self.state.psi  # mirrored ghost cells: zero normal derivative on the walls
        phi_x = (psi[1:-1, 2:] - psi[1:-1, :-2]) / (2 * self.dx)
        phi_y = (psi[2:, 1:-1] - psi[:-2, 1:-1]) / (2 * self.dx)
        phi, U = self.fields()
        # phi on y = 0 from the first two rows: zero slope at the wall, so phi = a + b y^2
        # and phi(0) = (9 phi_1 - phi_2) / 8 (second order)
        wall = (9.0 * psi[1, 1:-1] - psi[2, 1:-1]) / 8.0
        return {**pfhub_measures(phi, U, phi_x.ravel(), phi_y.ravel(), self.volume,
                                 self.params), **tips(self.grid.x, wall)}

    def contour(self) -> np.ndarray:
        return zero_contour(self.state.psi_interior, self.grid.x, self.grid.y)

    def bad(self) -> str | None:
        phi, U = self.fields()
        low, high = karma_rappel.PHI_RANGE
        ok = np.isfinite(phi) & np.isfinite(U) & (phi >= low) & (phi <= high)
        if ok.all():
            return None
        i = int(np.argmin(ok))
        return (f"phi = {phi[i]:.4g}, U = {U[i]:.4g} at cell x = {self.x[i].round(4).tolist()}"
                f"; phi must stay in {karma_rappel.PHI_RANGE}")


# --------------------------------------------------------------------------- the run


def run(config) -> xr.Dataset:
    params = model_params(config)
    solver = (_Grid if config.solver.name == "fd" else _Particles)(config, params)
    dt = solver.dt
    steps = step_count(config, dt, DEFAULT_T_END)
    log.info("pfhub_bm3 on %s: dt = %.4g (bound %.4g), %d steps", solver.solver, dt,
             solver.dt_bound, steps)
    record_steps, _ = record_schedule(steps, config.output)
    area = config.geometry.length**2
    records = {key: [] for key in ("step", "t", "solid_area", "solid_fraction", "free_energy",
                                   *LEVELS, "phi_min", "phi_max")}
    status = "completed"
    progress = Progress(steps)
    start = time.perf_counter()
    for target in record_steps:
        while solver.steps < target:
            solver.step()
        bad = solver.bad()
        if bad is not None:
            status = f"blow-up at step {solver.steps} (t = {solver.steps * dt:.5g}): {bad}"
            log.error(status)
            break
        phi, _ = solver.fields()
        values = solver.measure()
        records["step"].append(solver.steps)
        records["t"].append(solver.steps * dt)
        for key, value in values.items():
            records[key].append(value)
        records["solid_fraction"].append(values["solid_area"] / area)
        records["phi_min"].append(float(phi.min()))
        records["phi_max"].append(float(phi.max()))
        progress.update(solver.steps, solver.steps * dt, values["tip_phi05"],
                        records["solid_fraction"][-1])
    progress.close()
    wall = time.perf_counter() - start
    phi, U = solver.fields()
    contour = solver.contour()
    ds = dataset(records, phi, U, solver.x, solver.volume, contour, dt)
    if solver.solver == "sph_pfm":
        ds = ds.assign(walls(solver.domain))
    ds.attrs.update({
        "status": status, "solver": solver.solver, "steps": int(solver.steps),
        "dt_bound": solver.dt_bound, "loop_seconds": wall,
        "steps_per_second": float(solver.steps / wall) if wall > 0 else 0.0,
        "seconds_per_step": float(wall / solver.steps) if solver.steps else 0.0,
        # ru_maxrss is in KiB on Linux: PFHub's memory_usage unit is KB
        "peak_memory_kb": int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss),
        "cpu_architecture": platform.machine(), "cores": int(os.cpu_count() or 1),
        "coupling_lambda": float(params.coupling), **solver.attrs})
    return ds


def dataset(records, phi, U, x, volume, contour, dt) -> xr.Dataset:
    """The result: PFHub's series over ``time``, the final fields on the nodes, the contour."""
    unit = {"units": "1"}
    series = {
        "solid_area": "integral of (phi + 1) / 2 (PFHub's solid fraction)",
        "solid_fraction": "solid_area / domain area",
        "free_energy": "F = integral of W(n)^2 |grad phi|^2 / 2 + f_chem (KR5)",
        "tip_phi0": "tip position along y = 0: last phi = 0 crossing",
        "tip_phi05": "tip position along y = 0: last phi = 0.5 crossing (PFHub's tip)",
        "phi_min": "min phi", "phi_max": "max phi",
    }
    data = {key: ("time", np.asarray(records[key], dtype=float), {"long_name": name, **unit})
            for key, name in series.items()}
    return xr.Dataset(
        {
            **data,
            "step": ("time", np.asarray(records["step"], dtype=np.int64),
                     {"long_name": "time step index"}),
            "psi": (("snapshot", "node"), phi[None, :].copy(),
                    {"long_name": "phase field phi (+1 solid, -1 liquid)", **unit}),
            "T": (("snapshot", "node"), U[None, :].copy(),
                  {"long_name": "reduced temperature U = (T - T_m) / (L / c_p)", **unit}),
            "t_snapshot": ("snapshot", np.asarray(records["t"][-1:], dtype=float),
                           {"long_name": "time of each snapshot", **unit}),
            "volume": ("node", volume, {"long_name": "particle or cell area", **unit}),
            "contour_x": ("contour_point", contour[:, 0],
                          {"long_name": "final phi = 0 contour, x (NaN between lines, "
                                        "longest first)", **unit}),
            "contour_y": ("contour_point", contour[:, 1],
                          {"long_name": "final phi = 0 contour, y", **unit}),
            "dt": ((), float(dt), {"long_name": "time step", **unit}),
        },
        coords={
            "t": ("time", np.asarray(records["t"], dtype=float), {"long_name": "time", **unit}),
            "x": ("node", x[:, 0], {"long_name": "x", **unit}),
            "y": ("node", x[:, 1], {"long_name": "y", **unit}),
        },
    )
