"""The Gauss band (``narrow_band.refinement=gauss``, paper section 3, Fig. 7 c-d): psi on the
refinement particles at the Gauss points of the triangles of ``particles=mesh``
(:mod:`sphpf.discretization.gauss_band`), T on the mesh vertices (the domain particles)
everywhere, by :class:`sphpf.solvers.gauss_band.GaussBandSolver`.

The five steps of section 3 as the lattice band takes them (:mod:`sphpf.steppers.band`):
(1) the index sets around the diffuse interface and (2) the active points, by the same rules
(``half_width``, ``tol``, ``rebuild_margin``); (3) T at the active points by Eq. 34 from the
domain particles (:mod:`sphpf.discretization.band_rows`, cached by point id); (4) psi
stepped on the active points with the band kernel family's interpolants
(``narrow_band.kernel``), built at a rebuild for the points new to the band only and cached
by point id; (5) T stepped on the domain particles with the band's latent heat brought back
through the transposed Eq. 34 rows, so that the heat gained equals ``K sum_b V_b dpsi_b``
(V_b: the Gauss weights) to round-off (``narrow_band.coupling=transfer``; psi on the domain
particles read from the band by MLS-S4 rows built once). ``coupling=shared`` is the
paper's ("the domain particles that end up within the narrow band are considered as shared
particles"): the mesh vertices are band points beside the Gauss points
(:func:`sphpf.discretization.gauss_cloud.make_cloud`), a vertex's T and psi are its domain
particle's, and each domain particle takes Eq. 38's latent heat from its own psi (not the
band's ``K sum_b V_b dpsi_b`` by construction). With ``narrow_band.fine_heat`` T is stepped
on the active points too (U on the band, :mod:`sphpf.solvers.gauss_band`) under the band's
heat bound ``2 / (rho D)``, a point new to the band starting from Eq. 34's T.

The time step is the active operator's own bound, kept a guarantee at every rebuild: the
unit Laplacian psi's step applies on the active points (:func:`sphpf.discretization.
gauss_band.active_operator`, assembled from the cached rows) has its spectral radius
measured by the existing stability code (ARPACK's largest-magnitude Ritz values, as the
domain particles' bound takes them) for the first band and again for each rebuilt one. A
rebuilt band's measurement starts from the band before's dominant Ritz vector, with a
random part on the points new to the band (:class:`sphpf.stability.CarriedRadius`); the
first band's is ARPACK's from its random start. ``rho``, the bound psi's step is chosen
under, is ``BOUND_ALLOWANCE`` times the first band's radius; a rebuilt band whose radius
exceeds it raises ``rho`` and sub-cycles psi within the unchanged heat step, so the step is
under the bound of every band it is applied on. Eq. 37's bound from ``rho`` is
:func:`sphpf.solvers.band.psi_dt_bound` (the lattice band's formula); the heat step is the
domain particles' bound. Each row also stores its Gershgorin measure ``|L_ii| + sum_j
|L_ij|``, a bound that needs no eigensolve but is 1.7-1.9x the measured radius, so it never
certifies a band under ``rho``; the largest is reported (``band_gershgorin_rho``). Not
screened: modes of the band operator that grow at any dt (the domain particles' spectrum is
screened as always).

``solver.integrator``: Euler, or an SSP Runge-Kutta method (:mod:`sphpf.integrators`) whose
stages are this stepper's Euler step on one band (a rebuild follows the whole step). Each
stage is one Euler step of psi and T together: an SSP run starts psi unsub-cycled at the
shorter of its two steps (:func:`sphpf.steppers.band.whole_stages`, the lattice band's), and
a blend re-reads the shared particles' psi that Eq. 38's next latent heat counts from
(:meth:`sphpf.solvers.gauss_band.GaussBandSolver.refill`). A rebuilt band that raises
``rho`` sub-cycles psi within the stages and leaves the step first order in time (logged);
the issue-28 runs on the disk never raise it.

A rebuild's cost (issue 28; ``benchmarks/gauss_band_rebuild*.py``; docs: The narrow band,
"The Gauss band"): the stencil and Eq. 34 rows of the points new to the band (their
searches over the cells near them, :class:`sphpf.neighbors.CellGrid`), the sets as updates
of the last band's (:class:`sphpf.discretization.band_marks.BandMarks`) and the bound's
measurement over the whole active operator (not normal: a band's radius is not bounded by
its parts' or the last band's), the part that grows with the band's size. In 3D
(:mod:`sphpf.steppers.gauss_band3d`) the cloud, the sets and the step are the 3D ones.

A checkpoint holds the solver's state, ``rho`` and the last Ritz vector, the index sets
with their interface points (the marks are counted again from them on resume), the ids that
have rows (built again in one batch on resume: a row depends on its point alone) and the
rebuild log.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from sphpf import ConfigError, NumericalError
from sphpf.approx import build_interpolants
from sphpf.discretization import band, band_rows
from sphpf.discretization import gauss_band as gb
from sphpf.discretization import gauss_cloud as gc
from sphpf.discretization.band_marks import BandMarks
from sphpf.driver.schedule import run_time
from sphpf.integrators import Stages, run_clock
from sphpf.io import pack, unpack
from sphpf.solvers.band import band_bounds, psi_dt_bound
from sphpf.solvers.gauss_band import GaussBandSolver
from sphpf.solvers.sph_pfm import PHASE_RANGE, growth_horizon, step_bounds
from sphpf.stability import RANDOM_WAY_OUT, CarriedRadius
from sphpf.steppers.band import FINE_DIFFUSIVITY, INTERFACE_WIDTH, fine_heat_substeps, whole_stages
from sphpf.steppers.band_keys import band_kernel, check_half_width
from sphpf.steppers.particles import discretized

log = logging.getLogger(__name__)

#: the sets a checkpoint holds, as ``gauss.<name>``
SETS = ("active", "coefficient", "watch", "new", "interface")
#: rho over the first band's radius: a later band's up to this much larger changes nothing
BOUND_ALLOWANCE = 1.1
#: psi on the domain particles from the cloud: MLS-S4 within this many mean spacings
DOMAIN_PSI_H = 2.5


@dataclass
class GaussBandFields:
    """The Gauss band's view for probes (:mod:`sphpf.driver.probes`)."""

    params: object
    x: np.ndarray
    volume: np.ndarray
    psi: np.ndarray
    T: np.ndarray
    cloud: gc.GaussCloud
    cloud_psi: np.ndarray
    sets: gb.GaussSets
    marks: BandMarks
    pairs: np.ndarray
    stepper: GaussBandSolver
    rebuilds: int
    heat_gained: object
    domain: object
    wall_distance: np.ndarray
    kind: str = "gauss_band"
    cache: dict = field(default_factory=dict)


class GaussBandStepper:
    """psi on the Gauss points, T on the vertices (module docstring); the class attributes:
    the 2D pieces that :class:`sphpf.steppers.gauss_band3d.GaussBand3Stepper` replaces."""

    kind = "gauss_band"
    step_errors = (NumericalError,)
    marks_class, solver_class = BandMarks, GaussBandSolver
    step_bounds, psi_bound = staticmethod(step_bounds), staticmethod(psi_dt_bound)

    def __init__(self, config, problem, resume: dict | None = None):
        params = self.params = problem.params
        nb = self.nb = config.narrow_band
        disc, build_seconds = discretized(self, config, problem, "plain")
        clock = time.perf_counter()
        cloud = self.cloud = self._cloud(config, disc)
        width = INTERFACE_WIDTH[params.name](params)
        check_half_width(nb, self.kernel.h * cloud.spacing, width)
        self.widths = (nb.half_width * width, nb.rebuild_margin * width)
        self.pairs = gb.crossing_pairs(cloud)
        self.marks = self.marks_class(cloud, *self.widths, nb.tol, self.pairs)
        self.ghosts = (cloud.ghost_ids, cloud.ghost_map())  # the same for every band
        spectrum = disc.spectrum(growth_horizon(params, run_time(config, problem.t_end)))
        self.bounds = self.step_bounds(disc.ops, params, spectrum)
        if self.bounds.growing:
            raise NumericalError(f"the domain particles' Laplacian (max Re(lambda) = "
                                 f"{self.bounds.max_real:.3g}) has modes that grow at any dt: "
                                 f"choose another kernel or kernel.h ({RANDOM_WAY_OUT})")
        self.rows = gb.StencilRows(np.full(cloud.n, -1, dtype=np.int64))
        self.transfer_rows, self.transfer = band_rows.transfer_rows(cloud, disc)
        if cloud.vertices:  # a shared particle's T is its own (Eq. 34 at a vertex: itself)
            band_rows.store_rows(self.transfer_rows, cloud.vertex_start + np.arange(
                cloud.vertices), sp.identity(cloud.vertices, format="csr"))
        psi0, theta0 = self._initial(problem)
        self.sets = self._first_sets(psi0, resume)
        self.safety = config.scene.dt_safety if nb.psi_dt_safety is None else nb.psi_dt_safety
        self.heat_safety = config.scene.dt_safety
        self.radii = CarriedRadius() if resume is None else CarriedRadius(
            resume.get("gauss_ritz_ids"), resume.get("gauss_ritz"))
        self._start(disc, psi0, theta0, *self._steps(config, resume), resume)
        self.integrator = config.solver.integrator
        self.clock = run_clock(config, self.solver.dt, resume)
        solver = self.solver
        self.stages = Stages(solver.step, self._stage_arrays, solver.refill, self._set_dt,
                             lambda: [solver.latent_released], self._set_latent,
                             lambda arrays: arrays)
        self.attrs_built = {
            "dt_bound": float(min(self.psi_bound(2.0 / self.rho, params), self.bounds.heat)),
            "heat_dt_bound": float(self.bounds.heat), "solver": "sph_pfm",
            "narrow_band": "on", "band_refinement": "gauss", "gauss_degree": cloud.degree,
            "band_coupling": nb.coupling, "band_spacing": cloud.spacing,
            "refinement_particles": int(cloud.n), "band_vertices": int(cloud.vertices),
            "refinement_ghosts": int(cloud.size - cloud.n),
            "particle_spacing": float(disc.particles.spacing), "particles": int(self.n),
            "band_kernel": self.kernel.family, "band_stencil": "gauss",
            "fine_heat": "on" if nb.fine_heat else "off",
            "build_seconds": build_seconds, "spectrum_seconds": time.perf_counter() - clock,
            "growth_screen": float(spectrum.resolution), "integrator": self.integrator,
            **disc.refit_attrs(config.kernel.gamma)}
        log.info("%d domain particles (T); %d band points (Gauss points of degree %d, %d of "
                 "them shared vertices; mean spacing %.4g), %d ghosts; band %s rows, rho <= "
                 "%.4g: dt_psi = %.4g x %d substeps, heat dt < %.4g", self.n, cloud.n,
                 cloud.degree, cloud.vertices, cloud.spacing, cloud.size - cloud.n,
                 self.kernel.family, self.rho, solver.dt_psi, solver.substeps,
                 self.bounds.heat)

    def _steps(self, config, resume) -> tuple[float, int, int]:
        """``(dt_psi, substeps, fine_substeps)`` under ``rho`` (the first band's radius, or
        the checkpoint's as it was): psi at its bound, T at the domain particles', U on the
        band at the band's heat bound; an SSP run takes whole stages."""
        if resume is not None:
            self.rho = float(resume["gauss_rho"])
            return (float(resume["dt_psi"]), int(resume["substeps"]),
                    int(resume.get("fine_substeps", 0)))
        self.rho = BOUND_ALLOWANCE * self._radius()
        dt_psi, _, substeps = band_bounds(2.0 / self.rho, self.bounds.heat, self.params,
                                          config.scene.dt_safety, self.nb.psi_dt_safety,
                                          self.psi_bound)
        fine_substeps = self._fine_substeps(dt_psi)
        if config.solver.integrator != "euler":  # each SSP stage one whole Euler step
            dt_psi, substeps, _, fine_substeps = whole_stages(dt_psi, substeps, 1,
                                                              fine_substeps)
        return dt_psi, substeps, fine_substeps

    def _fine_substeps(self, dt_psi: float) -> int:
        """U on the band's heat substeps per psi step (0: off), at ``scene.dt_safety`` of
        the explicit bound ``2 / (rho D)`` on the band (rho: psi's active operator's)."""
        if not self.nb.fine_heat:
            return 0
        return fine_heat_substeps(dt_psi, FINE_DIFFUSIVITY[self.params.name](self.params),
                                  2.0 / self.rho, self.heat_safety)

    def _stage_arrays(self) -> list[np.ndarray]:
        """What an SSP stage blends: psi and T, and U on the band where it is stepped."""
        solver = self.solver
        return [solver.psi, solver.T, *([solver.U_fine] if solver.U_fine is not None else [])]

    def _cloud(self, config, disc) -> gc.GaussCloud:
        """The Gauss points of the domain particles' mesh, at ``narrow_band.gauss_degree`` or
        the degree ``narrow_band.spacing`` picks, with ghosts two stencil radii deep."""
        mesh = disc.particles.mesh
        if mesh is None:
            raise ConfigError(f"particles = {config.particles.distribution!r} is not allowed "
                              "with narrow_band.refinement=gauss: particles=mesh (its "
                              "cells hold the Gauss points)")
        self.kernel = band_kernel(config)
        # the paper's shared domain particles are band particles too (section 3): with
        # coupling=shared the cloud holds the mesh vertices beside the Gauss points
        shared = self.nb.coupling == "shared"
        degree = gc.pick_degree(mesh, self.nb.spacing, self.nb.gauss_degree, shared)
        reach = 2.0 * self.kernel.h * gc.mean_spacings(mesh, shared)[degree]
        return gc.make_cloud(mesh, disc.domain, degree, reach, shared)

    def _initial(self, problem):
        """psi and theta0 on the cloud, each ghost its parent's; T is the scene's."""
        cloud = self.cloud
        psi0, theta0, self.T0 = problem.initial(self.disc.domain, cloud.x[:cloud.n])
        parent = cloud.parent_of(np.arange(cloud.size))
        theta0 = np.full(cloud.size, self.params.theta0) if theta0 is None else \
            np.asarray(theta0, dtype=float)[parent]
        return np.asarray(psi0, dtype=float)[parent], theta0

    def _first_sets(self, psi0, resume) -> gb.GaussSets:
        """The first band (psi0's) or the checkpoint's, with their rows."""
        if resume is not None:
            missing = [f"gauss.{key}" for key in SETS if f"gauss.{key}" not in resume]
            if missing:  # the sets' fields of a checkpoint written before the marks
                raise ConfigError(f"resume = True is not allowed: the checkpoint holds no "
                                  f"{', '.join(missing)} (a Gauss band checkpoint of an older "
                                  "sphpf); start the run afresh (resume=false)")
            self.rows_for(resume["rows_nodes"])
            self.transfer(resume["transfer_nodes"])
            sets = gb.GaussSets(**{key: resume[f"gauss.{key}"] for key in SETS})
            self.marks.restore(sets, self.rows)
            return sets
        sets, _ = self._band(psi0)
        return sets

    def rows_for(self, ids) -> int:
        return gb.ensure_stencil_rows(self.rows, self.cloud, np.asarray(ids, np.int64),
                                      self.kernel)

    def _band(self, psi) -> tuple[gb.GaussSets, int]:
        """The sets around ``psi``'s interface (the marks updated from the last band's) with
        every row they need; rows built."""
        sets, left = self.marks.update(psi)
        added = self.rows_for(sets.new)
        coefficient = self.marks.coefficient(self.rows, sets, left)
        added += self.rows_for(coefficient)
        # with U on the band, the ring (read, not stepped) takes T by Eq. 34 too
        self.transfer(coefficient if self.nb.fine_heat else sets.active)
        return gb.with_coefficients(sets, coefficient), added

    def _start(self, disc, psi0, theta0, dt_psi, substeps, fine_substeps, resume) -> None:
        """psi on the domain particles' rows, the solver on the first band."""
        cloud = self.cloud
        if cloud.vertices:  # the shared particles' own psi (paper section 3: no re-interpolation)
            to_domain = sp.csr_matrix((np.ones(self.n), cloud.vertex_start + np.arange(
                self.n), np.arange(self.n + 1)), shape=(self.n, cloud.size))
        else:
            interp = build_interpolants("mls_s4", self.x, cloud.x,
                                        DOMAIN_PSI_H * cloud.spacing)
            to_domain = sp.csr_matrix((interp.N, interp.indices, interp.indptr),
                                      shape=(self.n, cloud.size))
        solver = self.solver = self.solver_class(
            disc.ops, self.params, psi0, theta0, np.full(self.n, self.T0),
            disc.particles.volume, cloud, dt_psi, substeps, to_domain, self.nb.tol,
            shared=self.nb.coupling == "shared", fine_substeps=fine_substeps)
        self.heat0 = float(disc.particles.volume @ solver.T[:self.n])
        self.rebuild_log = {"step": [], "added": [], "size": [], "seconds": []}
        # this process's rebuild seconds in the rows (stencil and Eq. 34) and the bound
        self.rebuild_parts = {"rows": 0.0, "bound": 0.0}
        if resume is not None:
            solver.restore(resume)
            self.rebuild_log.update(unpack("rebuild", resume))
        self._set_band()
        if fine_substeps and resume is None:  # U on the band starts from the particles' T
            solver.seed_fine(self.sets.coefficient)
        solver.update_domain_psi()
        self.volume = disc.particles.volume
        self.lattice_x = cloud.x[:cloud.n]  # the band's node positions (snapshots)
        self._wall_distance = None

    def _set_band(self) -> None:
        sets = self.sets
        fine = band.FineHeatSets(np.setdiff1d(sets.coefficient, sets.active,
                                              assume_unique=True), *self.ghosts) \
            if self.nb.fine_heat else None
        self.solver.set_band(sets.active, sets.coefficient, sets.watch, self.transfer_rows,
                             self.ghosts, fine)
        self.solver.set_stencil_rows(self.rows)

    @property
    def steps(self) -> int:
        return self.solver.steps

    @property
    def dt(self) -> float:
        return self.clock.schedule_dt(self.solver.dt)

    @property
    def t(self) -> float:
        return self.clock.time(self.solver.steps, self.solver.dt)

    def advance(self, t_stop: float = np.inf) -> None:
        """One step of the integrator (its stages on the same band; not past ``t_stop``),
        then a rebuild if the band is due one."""
        start = self.solver.steps
        self.clock.step(self.stages, t_stop)
        self.solver.steps = start + 1
        if self.solver.needs_rebuild():
            self.rebuild()

    def _set_dt(self, dt: float) -> None:
        self.solver.dt, self.solver.dt_psi = dt, dt / self.solver.substeps

    def _set_latent(self, values) -> None:
        self.solver.latent_released = values[0]

    def rebuild(self) -> None:
        """The band rebuilt around psi from the active set: the sets, the rows of the points
        new to it, the bound checked against them; the log gains (step, rows added, active
        points, seconds)."""
        began = time.perf_counter()
        rows_before = self.rows.built_seconds + self.transfer_rows.built_seconds
        self.sets, added = self._band(self.solver.psi)
        measured = time.perf_counter()
        self._keep_bound(self._radius())
        self.rebuild_parts["bound"] += time.perf_counter() - measured
        self.rebuild_parts["rows"] += self.rows.built_seconds + \
            self.transfer_rows.built_seconds - rows_before
        self._set_band()
        if self.solver.U_fine is not None:  # U at the points new to the band: Eq. 34's T
            self.solver.seed_fine(self.sets.new)
        for key, value in zip(self.rebuild_log, (self.solver.steps, added,
                                                 len(self.sets.active),
                                                 time.perf_counter() - began), strict=True):
            self.rebuild_log[key].append(value)

    def _radius(self) -> float:
        """The spectral radius of the active points' unit Laplacian (module docstring)."""
        active = self.sets.active
        return self.radii.measure(gb.active_operator(self.cloud, self.rows, active), active)

    def _keep_bound(self, radius: float) -> None:
        """A band's radius above ``rho``: ``rho`` raised, psi sub-cycled under it (module
        docstring)."""
        if radius <= self.rho:
            return
        self.rho = BOUND_ALLOWANCE * radius
        bound = self.safety * self.psi_bound(2.0 / self.rho, self.params)
        solver = self.solver
        substeps = max(solver.substeps, math.ceil(solver.dt / bound - 1e-12))
        solver.substeps, solver.dt_psi = substeps, solver.dt / substeps
        if solver.U_fine is not None:  # U's substeps under the raised bound too
            solver.fine_substeps = max(solver.fine_substeps,
                                       self._fine_substeps(solver.dt_psi))
        log.info("step %d: the band's spectral radius %.4g: psi in %d substeps of %.4g",
                 solver.steps, radius, substeps, solver.dt_psi)
        if substeps > 1 and self.integrator != "euler":
            log.warning("step %d: psi sub-cycled within each %s stage: the step is first "
                        "order in time from here (the substeps' error is not the stages')",
                        solver.steps, self.integrator)

    def state(self) -> dict[str, np.ndarray]:
        return {**self.solver.state(), **self.clock.state(), "gauss_rho": np.array(self.rho),
                "fine_substeps": np.array(self.solver.fine_substeps),
                "gauss_ritz_ids": self.radii.ids, "gauss_ritz": self.radii.vector,
                "rows_nodes": np.flatnonzero(self.rows.row_of >= 0),
                "transfer_nodes": np.flatnonzero(self.transfer_rows.row_of >= 0),
                **{f"gauss.{key}": getattr(self.sets, key) for key in SETS},
                **pack("rebuild", self.rebuild_log)}

    def heat_gained(self) -> float:
        """``sum_d V_d (T_d - T_d^0)``: the latent heat plus the heat operator's drift."""
        return float(self.volume @ self.solver.T[:self.n]) - self.heat0

    def fields(self) -> GaussBandFields:
        solver = self.solver
        if self._wall_distance is None:
            self._wall_distance = self.disc.domain.distance_to_boundary(self.x)
        return GaussBandFields(self.params, self.x, self.volume, solver.update_domain_psi(),
                               solver.T[:self.n], self.cloud, solver.psi, self.sets,
                               self.marks, self.pairs, solver, len(self.rebuild_log["step"]),
                               self.heat_gained, self.disc.domain, self._wall_distance)

    def keep(self) -> dict[str, np.ndarray]:
        solver = self.solver
        return {"psi": solver.psi_d[:self.n].copy(), "T": solver.T[:self.n].copy(),
                "cloud_psi": solver.psi.copy(), "active": self.sets.active.copy()}

    def snapshot(self, kept: dict) -> dict[str, np.ndarray]:
        """psi and T on the domain particles, the band's active points and their psi."""
        return {"psi": kept["psi"], "T": kept["T"], "band_ids": kept["active"],
                "band_psi": kept["cloud_psi"][kept["active"]]}

    def final_fields(self, kept: dict) -> GaussBandFields:
        view = self.fields()
        view.psi, view.T, view.cloud_psi = kept["psi"], kept["T"], kept["cloud_psi"]
        return view

    def attrs(self) -> dict:
        return {**self.attrs_built, **self.clock.attrs(),
                "band_psi_dt_bound": float(self.psi_bound(2.0 / self.rho, self.params)),
                "band_rho": float(self.rho),
                "band_gershgorin_rho": float(self.rows.gershgorin[:self.rows.count].max()),
                "band_dt_psi": float(self.solver.dt_psi),
                "band_substeps": int(self.solver.substeps),
                "fine_heat_substeps": int(self.solver.fine_substeps),
                "heat_substeps": int(self.solver.heat_substeps),
                "band_rebuild_seconds": float(sum(self.rebuild_log["seconds"])),
                **{f"band_rebuild_{part}_seconds": float(seconds)
                   for part, seconds in self.rebuild_parts.items()},
                "band_stencil_rows": int(self.rows.count),
                "band_stencil_rows_seconds": float(self.rows.built_seconds),
                "band_rows_built": int(self.transfer_rows.count),
                "band_rows_seconds": float(self.transfer_rows.built_seconds)}

    def blow_up(self) -> str | None:
        low_high = PHASE_RANGE[self.params.name]
        bad = self.solver.first_bad(low_high)
        if bad == -1:
            return None
        where = (f"Gauss point {bad}, x = {self.cloud.x[bad].round(4).tolist()}, psi = "
                 f"{self.solver.psi[bad]:.4g}" if bad >= 0 else
                 f"particle {-2 - bad}, T = {self.solver.T[-2 - bad]:.4g}")
        return f"{where}; psi must stay in {low_high}"
