"""The lattice band (paper section 3, Figs. 7 and 24): the heat equation on the domain particles
everywhere, the phase field only on a band of lattice nodes of spacing ``narrow_band.spacing``
around the interface, by :class:`sphpf.solvers.band.BandStepper`.

The five steps of section 3: (1) the band's index sets around the diffuse interface and (2)
its active nodes (:mod:`sphpf.discretization.band`); (3) T at the active nodes by Eq. 34
from the domain particles; (4) psi stepped on the active nodes; (5) T stepped on the domain
particles with the band's latent heat brought back conservatively. The band is rebuilt only
when psi in (tol, 1 - tol) comes within ``rebuild_margin`` of its edge; nodes keep their key
(i, j), so a rebuild builds Eq. 34 rows for the new nodes only. The index sets and
``narrow_band.tol``, ``half_width``, ``rebuild_margin`` read the phase on [0, 1]
(Karma-Rappel's ``(phi + 1) / 2``, :func:`sphpf.solvers.band.phase_of`).

Each model's time steps (:data:`SCHEDULES`): Kobayashi's psi at its band bound with the heat
step sub-cycling it (:func:`sphpf.solvers.band.band_bounds`); Karma-Rappel's each field at
its own bound (:func:`sphpf.solvers.band.band_schedule`), the domain particles' heat sweep as
one stencil where they form a lattice (:mod:`sphpf.solvers.lattice_heat`). With
``narrow_band.fine_heat`` U is stepped on the band's nodes too, at the band Laplacian's bound.

A checkpoint holds the stepper's state (psi on the whole key grid, T with its ghosts, the
step count, the time steps, the latent heat released), the band's index sets (they follow
psi at the last rebuild, not psi now), the nodes that have Eq. 34 rows (rebuilt on resume: a
row depends on its node alone) and the rebuild log.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np

from sphpf import ConfigError, NumericalError
from sphpf.discretization import band, band_rows, band_stencil
from sphpf.driver.schedule import run_time
from sphpf.integrators import Stages, fixed_dt, rkl2_stages, run_clock
from sphpf.io import pack, unpack
from sphpf.solvers.band import (
    BandStepper,
    band_bounds,
    band_schedule,
    phase_of,
    psi_dt_bound,
)
from sphpf.solvers.lattice_heat import heat_sweep, lattice_stencil
from sphpf.solvers.sph_pfm import PHASE_RANGE, growth_horizon, step_bounds
from sphpf.stability import RANDOM_WAY_OUT
from sphpf.steppers.band_keys import band_kernel
from sphpf.steppers.particles import SYMBOLS, discretized

log = logging.getLogger(__name__)

#: the band's index sets, checkpointed as ``band.<name>``
BAND_SETS = tuple(f.name for f in dataclasses.fields(band.BandSets))


def kobayashi_schedule(config, params, report, bounds) -> tuple[float, int, int, float]:
    """``(dt_psi, psi_substeps, heat_substeps, dt_bound)``: psi at its band bound
    (``narrow_band.psi_dt_safety``), the heat step sub-cycling it (``dt=auto``), or a
    checked ``dt``."""
    dt_psi, _, substeps = band_bounds(report.dt_max, bounds.heat, params,
                                      config.scene.dt_safety, config.narrow_band.psi_dt_safety)
    user_dt = fixed_dt(config)
    if user_dt != "auto":
        psi_bound = psi_dt_bound(report.dt_max, params)
        if user_dt >= psi_bound or user_dt >= bounds.heat:
            raise ConfigError(f"dt = {user_dt:g} is not allowed: above the stability bound "
                              f"(band psi dt < {psi_bound:.4g}, heat dt "
                              f"< {bounds.heat:.4g}); use dt=auto")
        dt_psi, substeps = float(user_dt), 1
    return dt_psi, substeps, 1, float(bounds.heat)


def karma_rappel_schedule(config, params, report, bounds) -> tuple[float, int, int, float]:
    """``(dt_psi, psi_substeps, heat_substeps, dt_bound)``: each field at its bound
    (``dt=auto``), or a given phi step under both (one heat step of as many substeps as
    its bound needs)."""
    dt = fixed_dt(config)
    psi_bound = psi_dt_bound(report.dt_max, params)
    dt_bound = float(min(psi_bound, bounds.feedback))
    if dt == "auto":
        return (*band_schedule(psi_bound, bounds.heat, bounds.feedback,
                               config.scene.dt_safety), dt_bound)
    if dt >= psi_bound or dt >= bounds.feedback:
        raise ConfigError(f"dt = {dt:g} is not allowed: above the stability bound (band phi "
                          f"dt < {psi_bound:.4g}, latent feedback dt < {bounds.feedback:.4g}); "
                          "use dt=auto")
    return float(dt), 1, math.floor(dt / bounds.heat) + 1, dt_bound  # substeps under it


def whole_stages(dt_psi: float, substeps: int, heat_substeps: int,
                 fine_substeps: int) -> tuple[float, int, int, int]:
    """The band's steps for an SSP integrator: no sub-cycling, each field stepped once a
    stage at the shortest of its sub-steps (psi's, the heat substep's, U's on the band). An
    SSP method is of its order only when each stage is one Euler step of the whole system;
    a sub-cycled stage is first order inside it, and the embedded pair does not see that
    error. Measured on the default job (U on the band at 2 substeps): ssprk2's tip(0.2)
    +0.46 % from its dt -> 0 limit with the substeps, +1.2e-5 without (at half the step)."""
    heat = dt_psi * substeps / heat_substeps
    stage = min(dt_psi, heat, dt_psi / fine_substeps if fine_substeps else math.inf)
    return stage, 1, 1, 1 if fine_substeps else 0


def fine_heat_substeps(dt_psi: float, diffusivity: float, unit_dt_max: float,
                       safety: float) -> int:
    """U on the band's explicit heat substeps per psi step: each at most ``safety`` times
    the band Laplacian's bound ``unit_dt_max / diffusivity`` (``unit_dt_max``: the bound at
    unit diffusivity); at least one."""
    return max(1, math.ceil(dt_psi * diffusivity / (safety * unit_dt_max) - 1e-12))


#: each model's band time steps; the models whose domain heat sweep may run as a stencil
SCHEDULES = {"kobayashi": kobayashi_schedule, "karma_rappel": karma_rappel_schedule}
HEAT_STENCIL_MODELS = ("karma_rappel",)
#: the diffusivity U on the band steps with; the interface width the band's widths count in
FINE_DIFFUSIVITY = {"kobayashi": lambda p: p.conductivity_max,
                    "karma_rappel": lambda p: p.diffusivity}
INTERFACE_WIDTH = {"kobayashi": lambda p: band.interface_width(p.eps_bar),
                   "karma_rappel": lambda p: p.interface_width}


@dataclass
class BandFields:
    """The band's view for probes (:mod:`sphpf.driver.probes`)."""

    params: object
    x: np.ndarray
    volume: np.ndarray
    psi: np.ndarray
    T: np.ndarray
    lattice: band.Lattice
    lattice_x: np.ndarray
    lattice_psi: np.ndarray
    phase: np.ndarray
    sets: band.BandSets
    inside: np.ndarray
    stepper: BandStepper
    rebuilds: int
    heat_gained: object
    domain: object
    wall_distance: np.ndarray
    kind: str = "band"
    cache: dict = field(default_factory=dict)


class LatticeBandStepper:
    """psi on the band's lattice nodes, T on the domain particles (module docstring)."""

    kind = "band"
    step_errors = (NumericalError,)  # a band that cannot be rebuilt: keep the records

    def __init__(self, config, problem, resume: dict | None = None):
        params = self.params = problem.params
        nb = self.nb = config.narrow_band
        disc, build_seconds = discretized(self, config, problem)
        spacing = problem.band_spacing
        # wall ghosts two stencil radii deep: a coefficient node past a wall reads one more
        self.kernel = band_kernel(config)
        lattice = self.lattice = band.make_lattice(disc.domain, spacing, 2.0 * self.kernel.h)
        clock = time.perf_counter()
        self.stencil = band_stencil.lattice_stencil(self.kernel, spacing, lattice.nx,
                                                    nb.stencil)
        report = band_stencil.stencil_report(self.stencil)
        spectrum = disc.spectrum(growth_horizon(params, run_time(config, problem.t_end)))
        bounds = step_bounds(disc.ops, params, spectrum)
        if report.growing or bounds.growing:
            raise NumericalError(
                f"the band's lattice Laplacian (max Re(lambda) = {report.max_real:.3g}) or "
                f"the domain particles' (max Re(lambda) = {bounds.max_real:.3g}) has modes "
                "that grow at any dt: choose another kernel (or narrow_band.kernel), kernel.h "
                f"or kernel.laplacian ({RANDOM_WAY_OUT})")
        spectrum_seconds = time.perf_counter() - clock  # the stencil, its bound, the check
        dt_psi, substeps, heat_substeps, dt_bound = SCHEDULES[params.name](config, params,
                                                                         report, bounds)
        heat_stencil = lattice_stencil(
            np.vstack([self.x, disc.ghosts.x]), self.n, disc.ops.indptr, disc.ops.indices,
            disc.ops.laplacian, disc.particles.spacing) \
            if params.name in HEAT_STENCIL_MODELS else None
        if resume is not None:  # the steps as they were (the spectra may differ in last bits)
            dt_psi, substeps = float(resume["dt_psi"]), int(resume["substeps"])
            heat_substeps = int(resume["heat_substeps"])
        # a resumed run's count (dt=adaptive checkpoints its last step, not the cap's)
        fine_substeps = int(resume["fine_substeps"]) if resume is not None else \
            self._fine_substeps(config, report, dt_psi)
        if config.solver.integrator != "euler" and resume is None:
            dt_psi, substeps, heat_substeps, fine_substeps = whole_stages(
                dt_psi, substeps, heat_substeps, fine_substeps)
        # RKL2 in place of U's substeps where it takes fewer stages (0: substeps)
        fine_rkl2 = rkl2_stages(fine_substeps) if nb.fine_heat_rkl2 else 0
        self._start(config, problem, resume, dt_psi, substeps, heat_substeps, heat_stencil,
                    fine_substeps, fine_rkl2)
        self.attrs_built = {
            "dt_bound": dt_bound, "heat_dt_bound": float(bounds.heat), "solver": "sph_pfm",
            "narrow_band": "on", "band_spacing": float(spacing),
            "particle_spacing": float(disc.particles.spacing), "particles": int(self.n),
            "band_dt_psi": float(dt_psi), "band_substeps": int(substeps),
            "heat_substeps": int(heat_substeps),
            "band_psi_dt_bound": float(psi_dt_bound(report.dt_max, params)),
            "band_stencil_size": int(len(self.stencil.offsets)), "band_stencil": nb.stencil,
            "band_kernel": self.kernel.family, "band_stencil_gamma": float(self.stencil.gamma),
            "band_stencil_spread": float(self.stencil.spread),
            "heat_sweep": heat_sweep(heat_stencil),
            "fine_heat": "on" if nb.fine_heat else "off",
            "fine_heat_substeps": int(fine_substeps), "fine_heat_rkl2_stages": int(fine_rkl2),
            "lattice_nodes": int(lattice.size),
            "integrator": config.solver.integrator,
            "build_seconds": build_seconds, "spectrum_seconds": spectrum_seconds,
            "growth_screen": float(spectrum.resolution),
            **disc.refit_attrs(config.kernel.gamma)}
        self._log(config, bounds.heat, report.dt_max)

    def _log(self, config, heat_dt: float, band_dt: float) -> None:
        """Which family builds which operator (with narrow_band.kernel set, kernel= builds
        T's alone), the bounds and the steps."""
        a = self.attrs_built
        log.info("%d domain particles (%s: T), %d ghosts, heat dt < %.4g; band spacing %g, %s "
                 "%s stencil of %d (spread %.3g: psi%s), unit-Laplacian dt < %.4g; dt_psi = "
                 "%.4g x %d substeps, %d heat substeps; heat sweep %s", self.n,
                 config.kernel.family, self.disc.ops.n_points - self.n, heat_dt,
                 a["band_spacing"], a["band_kernel"], a["band_stencil"], a["band_stencil_size"],
                 a["band_stencil_spread"], ", U" if self.nb.fine_heat else "", band_dt,
                 a["band_dt_psi"], a["band_substeps"], a["heat_substeps"], a["heat_sweep"])

    def _fine_substeps(self, config, report, dt_psi: float) -> int:
        """U on the band's heat substeps per psi step at the band Laplacian's bound (0: off)."""
        if not self.nb.fine_heat:
            return 0
        return fine_heat_substeps(dt_psi, FINE_DIFFUSIVITY[self.params.name](self.params),
                                  report.dt_max, config.scene.dt_safety)

    def _start(self, config, problem, resume, dt_psi, substeps, heat_substeps, heat_stencil,
               fine_substeps, fine_rkl2) -> None:
        """The band around the initial phase (or the checkpoint's), its rows, the stepper."""
        params, lattice, nb, disc = self.params, self.lattice, self.nb, self.disc
        self.lattice_x = lattice.points()
        psi0, theta0, T0 = problem.initial(disc.domain, self.lattice_x)
        width = INTERFACE_WIDTH[params.name](params)
        spacing = lattice.spacing
        self.cells = dict(half_width_cells=nb.half_width * width / spacing,
                          margin_cells=nb.rebuild_margin * width / spacing,
                          halo_cells=self.kernel.h)
        # a resumed band is the stored one: the sets are psi's at the last rebuild; sets of
        # psi now are another band (3243 active nodes against 3149, measured) and another run
        self.sets = band.band_sets(lattice, phase_of(psi0, params.name), nb.tol, **self.cells) \
            if resume is None else band.BandSets(**{key: resume[f"band.{key}"]
                                                    for key in BAND_SETS})
        band.check_reach(lattice, self.sets, self.stencil.offsets)
        self.rows, self.transfer = band_rows.transfer_rows(lattice, disc)
        # resumed: the rows of every node that had one, in one batch (a row depends on its
        # node's position alone: bit-identical to the rows built rebuild by rebuild)
        self.transfer(self.sets.active if resume is None else resume["rows_nodes"])
        self.fine = (lambda sets: band.fine_heat_sets(lattice, sets)) if fine_substeps else None
        fine_sets = self.fine(self.sets) if self.fine is not None else None
        if fine_sets is not None and resume is None:
            self.transfer(fine_sets.ring)
        theta0 = np.full(lattice.size, params.theta0) if theta0 is None else theta0
        solver = self.solver = BandStepper(
            disc.ops, params, psi0, theta0, np.full(self.n, T0), disc.particles.volume,
            self.stencil, lattice.volume, dt_psi, substeps, band.bilinear_rows(lattice, self.x),
            nb.tol, heat_substeps, heat_stencil, fine_substeps, fine_rkl2)
        solver.fill_walls(lattice.ghost_ids, lattice.ghost_map)  # the seed's psi past a wall
        self.heat0 = float(disc.particles.volume @ solver.T[:self.n])  # T^0's, before restore
        self.rebuild_log = {"step": [], "added": [], "size": [], "seconds": []}
        if resume is not None:
            solver.restore(resume)
            self.rebuild_log.update(unpack("rebuild", resume))
        solver.set_band(self.sets.active, self.sets.coefficient, self.sets.watch, self.rows,
                        band.ghost_rows(lattice, self.sets.active), fine_sets)
        if fine_sets is not None and resume is None:
            solver.seed_fine(np.concatenate([self.sets.active, fine_sets.ring]))
        solver.update_domain_psi()
        self.inside = np.flatnonzero(lattice.inside)
        self.volume = disc.particles.volume
        self.integrator = config.solver.integrator
        self.clock = run_clock(config, solver.dt, resume)
        self.stages = Stages(solver.step, self._stage_arrays, solver.refill, self._set_dt,
                             lambda: [solver.latent_released], self._set_latent,
                             self._measured)
        self._wall_distance = None

    @property
    def steps(self) -> int:
        return self.solver.steps

    @property
    def dt(self) -> float:
        """One step of the integrator (the solver's, as a checkpoint restored it; with
        ``dt=adaptive`` the cap of its steps)."""
        return self.clock.schedule_dt(self.solver.dt)

    @property
    def t(self) -> float:
        return self.clock.time(self.solver.steps, self.solver.dt)

    def advance(self, t_stop: float = np.inf) -> None:
        """One step of the integrator (its stages on the same band; of the clock's length,
        not past ``t_stop``), then a rebuild if the band is due one."""
        solver = self.solver
        start = solver.steps
        self.clock.step(self.stages, t_stop)
        solver.steps = start + 1
        if solver.needs_rebuild():
            self.rebuild()

    def _set_dt(self, dt: float) -> None:
        """A step of ``dt``: its psi substeps (and U's on the band) shortened alike."""
        solver = self.solver
        solver.dt, solver.dt_psi = dt, dt / solver.substeps

    def _stage_arrays(self) -> list[np.ndarray]:
        solver = self.solver
        return [solver.psi, solver.T, *([solver.U_fine] if solver.U_fine is not None else [])]

    def _measured(self, arrays: list[np.ndarray]) -> list[np.ndarray]:
        """psi, T and U at the active nodes (U's ring is T's, set at each stage)."""
        if self.solver.U_fine is None:
            return arrays
        return [*arrays[:2], arrays[2][self.solver.active]]

    def _set_latent(self, values: list[float]) -> None:
        self.solver.latent_released = values[0]

    def rebuild(self) -> None:
        """The band rebuilt around the phase from the active set: the new sets, the new
        nodes' Eq. 34 rows (and, with U on the band, U at its new nodes from the domain
        particles), the stepper's band; the rebuild log gains (step, nodes added, active
        nodes, seconds)."""
        began = time.perf_counter()
        solver, lattice = self.solver, self.lattice
        sets = band.band_sets(lattice, phase_of(solver.psi, self.params.name), self.nb.tol,
                              previous=self.sets.active, **self.cells)
        band.check_reach(lattice, sets, self.stencil.offsets)
        fine_sets = self.fine(sets) if self.fine is not None else None
        added = self.transfer(sets.new) + (self.transfer(fine_sets.ring)
                                           if fine_sets is not None else 0)
        solver.set_band(sets.active, sets.coefficient, sets.watch, self.rows,
                        band.ghost_rows(lattice, sets.active), fine_sets)
        if fine_sets is not None:
            solver.seed_fine(sets.new)
        self.sets = sets
        for key, value in zip(self.rebuild_log, (solver.steps, added, len(sets.active),
                                                 time.perf_counter() - began), strict=True):
            self.rebuild_log[key].append(value)

    def state(self) -> dict[str, np.ndarray]:
        return {**self.solver.state(), **self.clock.state(),
                "fine_substeps": np.array(self.solver.fine_substeps),
                "rows_nodes": np.flatnonzero(self.rows.row_of >= 0),
                **{f"band.{key}": getattr(self.sets, key) for key in BAND_SETS},
                **pack("rebuild", self.rebuild_log)}

    def heat_gained(self) -> float:
        """``sum_d V_d (T_d - T_d^0)``: the latent heat plus the heat operator's drift."""
        return float(self.disc.particles.volume @ self.solver.T[:self.n]) - self.heat0

    def fields(self) -> BandFields:
        solver = self.solver
        if self._wall_distance is None:
            self._wall_distance = self.disc.domain.distance_to_boundary(self.x)
        return BandFields(self.params, self.x, self.disc.particles.volume,
                          solver.update_domain_psi(), solver.T[:self.n], self.lattice,
                          self.lattice_x, solver.psi, phase_of(solver.psi, self.params.name),
                          self.sets, self.inside, solver, len(self.rebuild_log["step"]),
                          self.heat_gained, self.disc.domain, self._wall_distance)

    def keep(self) -> dict[str, np.ndarray]:
        solver = self.solver
        return {"psi": solver.psi_d[:self.n].copy(), "T": solver.T[:self.n].copy(),
                "lattice_psi": solver.psi.copy(), "active": self.sets.active.copy()}

    def snapshot(self, kept: dict) -> dict[str, np.ndarray]:
        """psi and T on the domain particles, the band's active nodes and their psi."""
        return {"psi": kept["psi"], "T": kept["T"], "band_ids": kept["active"],
                "band_psi": kept["lattice_psi"][kept["active"]]}

    def final_fields(self, kept: dict) -> BandFields:
        view = self.fields()
        view.psi, view.T, view.lattice_psi = kept["psi"], kept["T"], kept["lattice_psi"]
        return view

    def attrs(self) -> dict:
        """The band's attributes, its rebuilds' and rows' totals included."""
        return {**self.attrs_built, **self.clock.attrs(),
                "band_rebuild_seconds": float(sum(self.rebuild_log["seconds"])),
                "band_rows_built": int(self.rows.count),
                "band_rows_seconds": float(self.rows.built_seconds)}

    def blow_up(self) -> str | None:
        phase, heat = SYMBOLS[self.params.name]
        low_high = PHASE_RANGE[self.params.name]
        bad = self.solver.first_bad(low_high)
        if bad == -1:
            return None
        where = (f"band node {bad}, x = {self.lattice_x[bad].round(4).tolist()}, {phase} = "
                 f"{self.solver.psi[bad]:.4g}" if bad >= 0 else
                 f"particle {-2 - bad}, {heat} = {self.solver.T[-2 - bad]:.4g}")
        return f"{where}; {phase} must stay in {low_high}"
