"""The 3D lattice band (issue 30, item 2): phi of the Karma-Rappel model (KR1c), or psi of
Kobayashi's (Eq. 26 cubic in 3D, with T for U and its one conductivity for D), on a cubic
lattice band of spacing ``narrow_band.spacing`` around the interface, U on the coarse
domain lattice particles everywhere (``particles=lattice``, a whole multiple of the band's
spacing) and, with ``narrow_band.fine_heat``, on the band's nodes too; stepped by
:class:`sphpf.solvers.band3d.Band3Stepper` over :mod:`sphpf.discretization.band3d`. With
U on the band, ``narrow_band.fine_heat_ring`` picks the ring's rows from the particles
(trilinear or tricubic) and ``narrow_band.fine_heat_feedback`` feeds the band's U back
into the particles it covers (none, inject, average; docs: The narrow band, "In 3D").

The 2D lattice band's design (:mod:`sphpf.steppers.band`) in 3D: the index sets on the
phase ``(phi + 1) / 2`` (Kobayashi's psi; ``narrow_band.tol``, ``half_width``,
``rebuild_margin`` in interface widths of ``2 sqrt 2 atanh(0.8) W0``, Kobayashi's of
eps_bar as in 2D); a rebuild when phi in (tol, 1 - tol)
reaches the watch set (nodes keep their key, so a rebuild builds rows for new nodes only);
the time steps from the band stencil's own bound (its Laplacian's Fourier symbol,
:func:`sphpf.discretization.band_stencil3d.stencil_report3d`, in the model's cubic
phase-field limit, :data:`sphpf.solvers.fd3d.DT_LIMITS`) and the coarse heat's
(the domain particles' spectrum, :func:`sphpf.solvers.sph_pfm3d.step_bounds3d`), each
field at its own bound (:func:`sphpf.solvers.band.band_schedule`); U on the band at the
band Laplacian's bound. Explicit Euler, ``dt=auto`` only.

A checkpoint holds the solver's state (phi on the whole key grid, U with its ghosts and on
the band, the step count, the steps, the latent heat released), the index sets, the nodes
that have rows (rebuilt on resume: a trilinear row depends on its node alone) and the
rebuild log.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np

from sphpf import NumericalError
from sphpf.config import fail
from sphpf.discretization import band, band3d
from sphpf.discretization.band_stencil3d import (
    KINDS,
    lattice_stencil3d,
    stencil_report3d,
)
from sphpf.driver.schedule import run_time
from sphpf.integrators import FixedClock, fixed_dt
from sphpf.io import pack, unpack
from sphpf.solvers.band import band_schedule, phase_of
from sphpf.solvers.band3d import HEAT_COEFFICIENT, Band3Stepper, copy_mirrors
from sphpf.solvers.fd3d import DT_LIMITS, crystal_rotation
from sphpf.solvers.sph_pfm import PHASE_RANGE, growth_horizon
from sphpf.solvers.sph_pfm3d import ANISOTROPY, step_bounds3d
from sphpf.stability import RANDOM_WAY_OUT
from sphpf.steppers.band import INTERFACE_WIDTH, fine_heat_substeps
from sphpf.steppers.band_keys import band_kernel
from sphpf.steppers.gauss_band3d import check_gauss3d
from sphpf.steppers.particles import check_3d, discretized

log = logging.getLogger(__name__)

#: ``narrow_band.fine_heat_feedback``: a particle takes the band's U when every node within
#: this many particle spacings (along each axis) is active
FEEDBACK_REACH = 1
#: ``narrow_band.fine_heat_feedback``: none (one-way coupling), inject (a fed particle takes
#: its node's U), average (the trilinear hat's volume-weighted mean of the band's U)
FEEDBACKS = ("none", "inject", "average")
#: ``narrow_band.fine_heat_ring``: the ring's rows from the particles
RINGS = ("trilinear", "tricubic")

#: the band's index sets, checkpointed as ``band.<name>``
BAND_SETS = tuple(f.name for f in dataclasses.fields(band.BandSets))


def check_band3d(config, params) -> None:
    """What the 3D band takes besides the 3D particles' keys, each refusal naming its key:
    a model of the 3D particles (Kobayashi's with equal conductivities), a stencil kind of
    :data:`sphpf.discretization.band_stencil3d.KINDS`, explicit Euler at ``dt=auto``, U on
    the band by substeps (no RKL2); the Gauss band of a 3D mesh
    (``narrow_band.refinement=gauss``) its own (:func:`sphpf.steppers.gauss_band3d.
    check_gauss3d`)."""
    nb = config.narrow_band
    if nb.refinement == "gauss":  # the Gauss band of a 3D mesh: its own keys
        check_gauss3d(config, params, config.geometry.name)
        return
    uneven = params.name == "kobayashi" and \
        params.conductivity_liquid != params.conductivity_solid
    refused = [
        (params.name not in ANISOTROPY, "model", params.name,
         f"one of {sorted(ANISOTROPY)} on the 3D band"),
        (uneven, "model.conductivity_solid", getattr(params, "conductivity_solid", None),
         f"model.conductivity_liquid = {getattr(params, 'conductivity_liquid', None)} on "
         "the 3D band (its domain heat sweep and U on the band step one conductivity)"),
        (config.particles.distribution != "lattice", "particles",
         config.particles.distribution, "lattice for the 3D band (its U reaches the band by "
         "trilinear rows over the particles' lattice)"),
        (nb.stencil not in KINDS, "narrow_band.stencil", nb.stencil,
         " or ".join(KINDS) + " in 3D"),
        (config.solver.integrator != "euler", "solver.integrator", config.solver.integrator,
         "euler on the 3D band"),
        (fixed_dt(config) != "auto", "dt", fixed_dt(config), "auto or null on the 3D band "
         "(each field at its own bound)"),
        (nb.fine_heat_rkl2, "narrow_band.fine_heat_rkl2", nb.fine_heat_rkl2,
         "false on the 3D band"),
        (nb.fine_heat_feedback not in FEEDBACKS, "narrow_band.fine_heat_feedback",
         nb.fine_heat_feedback, " or ".join(FEEDBACKS)),
        (nb.fine_heat_feedback != "none" and not nb.fine_heat,
         "narrow_band.fine_heat_feedback", nb.fine_heat_feedback,
         "none without narrow_band.fine_heat (it reads U on the band)"),
        (nb.fine_heat_ring not in RINGS, "narrow_band.fine_heat_ring", nb.fine_heat_ring,
         " or ".join(RINGS))]
    for bad, key, value, allowed in refused:
        if bad:
            fail(key, value, allowed)


@dataclass
class Band3Fields:
    """The 3D band's view for probes (:mod:`sphpf.driver.probes`, kind ``band3d``)."""

    params: object
    x: np.ndarray
    volume: np.ndarray
    psi: np.ndarray
    T: np.ndarray
    lattice: band3d.Lattice3
    lattice_psi: np.ndarray
    phase: np.ndarray
    sets: band.BandSets
    stepper: Band3Stepper
    rebuilds: int
    heat_gained: object
    domain: object
    kind: str = "band3d"
    cache: dict = field(default_factory=dict)


class LatticeBand3Stepper:
    """phi on the 3D band's lattice nodes, U on the domain particles (module docstring)."""

    kind = "band3d"
    step_errors = (NumericalError,)  # a band that cannot be rebuilt: keep the records

    def __init__(self, config, problem, resume: dict | None = None):
        params = self.params = problem.params
        nb = self.nb = config.narrow_band
        check_band3d(config, params)
        disc, build_seconds = discretized(self, config, problem)
        check_3d(config, params, disc.domain)
        clock = time.perf_counter()
        self.kernel = band_kernel(config)
        lattice = self.lattice = band3d.make_lattice3(disc.domain, problem.band_spacing,
                                                     self.kernel.h)
        self.stencil = lattice_stencil3d(self.kernel, lattice.spacing, lattice.nx,
                                         lattice.ny, nb.stencil)
        band3d.check_reach3(lattice, self.stencil.radius_cells)
        report = stencil_report3d(self.stencil)
        spectrum = disc.spectrum(growth_horizon(params, run_time(config, problem.t_end)))
        bounds = step_bounds3d(params, spectrum)
        if report.growing or bounds.growing:
            raise NumericalError(
                f"the 3D band's lattice Laplacian (max Re(lambda) = {report.max_real:.3g}) or "
                f"the domain particles' (max Re(lambda) = {bounds.max_real:.3g}) has modes "
                "that grow at any dt: choose another kernel (or narrow_band.kernel) or "
                f"kernel.h ({RANDOM_WAY_OUT})")
        spectrum_seconds = time.perf_counter() - clock
        rho = 2.0 / report.dt_max
        psi_bound = DT_LIMITS[params.name](params, rho, math.sqrt(0.5 * rho))["phase_field"]
        safety = config.scene.dt_safety
        dt_psi, substeps, heat_substeps = band_schedule(psi_bound, bounds.heat,
                                                        bounds.feedback, safety)
        fine_substeps = fine_heat_substeps(dt_psi, HEAT_COEFFICIENT[params.name](params),
                                           report.dt_max, safety) if nb.fine_heat else 0
        if resume is not None:  # the steps as they were (the spectra may differ in last bits)
            dt_psi, substeps = float(resume["dt_psi"]), int(resume["substeps"])
            heat_substeps = int(resume["heat_substeps"])
            fine_substeps = int(resume["fine_substeps"])
        self._transfer_rows(lattice, disc.particles.spacing)
        self._start(config, problem, resume, dt_psi, substeps, heat_substeps, fine_substeps)
        self.attrs_built = {
            "dt_bound": float(min(psi_bound, bounds.feedback)),
            "heat_dt_bound": float(bounds.heat), "solver": "sph_pfm", "narrow_band": "on",
            "band_spacing": float(lattice.spacing),
            "particle_spacing": float(disc.particles.spacing), "particles": int(self.n),
            "band_dt_psi": float(dt_psi), "band_substeps": int(substeps),
            "heat_substeps": int(heat_substeps), "band_psi_dt_bound": float(psi_bound),
            "band_stencil_size": int(len(self.stencil.offsets)), "band_stencil": nb.stencil,
            "band_kernel": self.kernel.family, "band_transfer": "trilinear",
            "fine_heat": "on" if nb.fine_heat else "off",
            "fine_heat_substeps": int(fine_substeps), "lattice_nodes": int(lattice.size),
            "fine_heat_feedback": nb.fine_heat_feedback,
            "fine_heat_ring": nb.fine_heat_ring if nb.fine_heat else "none",
            "integrator": "euler", "build_seconds": build_seconds,
            "spectrum_seconds": spectrum_seconds, "growth_screen": float(spectrum.resolution)}
        log.info("%d domain particles (U), band spacing %g: %s stencil of %d, unit-Laplacian "
                 "dt < %.4g; dt_psi = %.4g x %d substeps, %d heat substeps, U on the band %d "
                 "substeps", self.n, lattice.spacing, nb.stencil, len(self.stencil.offsets),
                 report.dt_max, dt_psi, substeps, heat_substeps, fine_substeps)

    def _transfer_rows(self, lattice, particle_spacing: float) -> None:
        """The row caches between the particles' lattice and the band's (trilinear, and the
        ring's tricubic ones with ``narrow_band.fine_heat_ring=tricubic``) and each domain
        particle's band node (the aligned lattices: phi there by index)."""
        m, grid = band3d.particle_lattice(lattice, self.x, particle_spacing)
        self.m = m
        self.rows, self.transfer = band3d.trilinear_rows(lattice, m, grid, self.n)
        self.ring_rows, self.ring_transfer = band3d.tricubic_rows(lattice, m, grid, self.n) \
            if self.nb.fine_heat_ring == "tricubic" else (None, None)
        keys = np.rint((self.x - lattice.origin) / lattice.spacing).astype(np.int64)
        self.particle_nodes = lattice.flat(keys[:, 0], keys[:, 1], keys[:, 2])

    def _start(self, config, problem, resume, dt_psi, substeps, heat_substeps,
               fine_substeps) -> None:
        """The band around the initial phase (or the checkpoint's), its rows, the solver."""
        params, lattice, nb, disc = self.params, self.lattice, self.nb, self.disc
        phi0, _, U0 = problem.initial(disc.domain, lattice.points())
        width = INTERFACE_WIDTH[params.name](params)
        self.cells = dict(half_width_cells=nb.half_width * width / lattice.spacing,
                          margin_cells=nb.rebuild_margin * width / lattice.spacing,
                          halo_cells=self.kernel.h)
        self.sets = band3d.band_sets3(lattice, phase_of(phi0, params.name), nb.tol,
                                      **self.cells) if resume is None else \
            band.BandSets(**{key: resume[f"band.{key}"] for key in BAND_SETS})
        ring = band3d.ring3(lattice, self.sets) if fine_substeps else None
        self.transfer(self.sets.active if resume is None else resume["rows_nodes"])
        if ring is not None:
            self.transfer(ring)
        solver = self.solver = Band3Stepper(
            disc.ops, params, phi0, np.full(self.n, U0), disc.particles.volume, self.stencil,
            lattice.volume, crystal_rotation(params.theta0), dt_psi, substeps, heat_substeps,
            fine_substeps, nb.tol)
        copy_mirrors(solver.psi, lattice.ghost_ids, lattice.ghost_source)  # the seed's
        self.heat0 = float(disc.particles.volume @ solver.T[:self.n])  # U^0's, before restore
        self.rebuild_log = {"step": [], "added": [], "size": [], "seconds": []}
        if resume is not None:
            solver.restore(resume)
            self.rebuild_log.update(unpack("rebuild", resume))
        solver.set_band(self.sets, lattice, self.rows, band3d.mirrors3(lattice, self.sets),
                        ring)
        self._set_feedback()
        self._set_ring_rows(ring)
        if ring is not None and resume is None:
            solver.seed_fine(np.concatenate([self.sets.active, ring]))
            copy_mirrors(solver.U_fine, lattice.ghost_ids, lattice.ghost_source)
        solver.refill()
        self.volume = disc.particles.volume
        self.clock = FixedClock("euler")
        self.lattice_x = None  # no band snapshots in 3D (the result keeps the particles')

    @property
    def steps(self) -> int:
        return self.solver.steps

    @property
    def dt(self) -> float:
        return self.solver.dt

    @property
    def t(self) -> float:
        return self.solver.steps * self.solver.dt

    def advance(self, t_stop: float = np.inf) -> None:
        """One step (Euler), then a rebuild if the band is due one."""
        self.solver.step()
        if self.solver.needs_rebuild():
            self.rebuild()

    def rebuild(self) -> None:
        """The band rebuilt around the phase from the active set: the new sets, the new
        nodes' rows (and U at the band's new nodes from the domain particles), the solver's
        band; the rebuild log gains (step, rows built, active nodes, seconds)."""
        began = time.perf_counter()
        solver, lattice = self.solver, self.lattice
        sets = band3d.band_sets3(lattice, phase_of(solver.psi, self.params.name),
                                 self.nb.tol, previous=self.sets.active, **self.cells)
        ring = band3d.ring3(lattice, sets) if solver.U_fine is not None else None
        added = self.transfer(sets.new) + (self.transfer(ring) if ring is not None else 0)
        solver.set_band(sets, lattice, self.rows, band3d.mirrors3(lattice, sets), ring)
        if ring is not None:
            solver.seed_fine(sets.new)
        self.sets = sets
        self._set_feedback()
        self._set_ring_rows(ring)
        for key, value in zip(self.rebuild_log, (solver.steps, added, len(sets.active),
                                                 time.perf_counter() - began), strict=True):
            self.rebuild_log[key].append(value)

    def _set_ring_rows(self, ring) -> None:
        """``narrow_band.fine_heat_ring=tricubic``: the ring's own rows (built for its new
        nodes), read by the solver's ring interpolation instead of the trilinear ones."""
        if self.ring_rows is None or ring is None:
            return
        self.ring_transfer(ring)
        self.solver.set_ring_rows(self.ring_rows)

    def _set_feedback(self) -> None:
        """``narrow_band.fine_heat_feedback``: the particles whose node lies a particle
        spacing (``m`` band spacings, :data:`FEEDBACK_REACH`) or more inside the active set
        take U from the band after each heat step (:func:`sphpf.discretization.band3d.
        feedback_particles3`)."""
        if self.nb.fine_heat_feedback == "none":
            return
        reach = FEEDBACK_REACH * self.m
        fed = band3d.feedback_particles3(self.lattice, self.sets, self.particle_nodes, reach)
        ids, weights = band3d.feedback_rows3(self.lattice, self.particle_nodes[fed], self.m,
                                             self.nb.fine_heat_feedback == "average")
        self.solver.set_feedback(fed, ids, weights)

    def state(self) -> dict[str, np.ndarray]:
        return {**self.solver.state(),
                "rows_nodes": np.flatnonzero(self.rows.row_of >= 0),
                **{f"band.{key}": getattr(self.sets, key) for key in BAND_SETS},
                **pack("rebuild", self.rebuild_log)}

    def heat_gained(self) -> float:
        """``sum_d V_d (U_d - U_d^0)``: the latent heat plus the heat operator's drift."""
        return float(self.disc.particles.volume @ self.solver.T[:self.n]) - self.heat0

    def phi_on_particles(self, phi: np.ndarray) -> np.ndarray:
        return phi[self.particle_nodes]

    def fields(self) -> Band3Fields:
        solver = self.solver
        return Band3Fields(self.params, self.x, self.volume,
                           self.phi_on_particles(solver.psi), solver.T[:self.n], self.lattice,
                           solver.psi, phase_of(solver.psi, self.params.name), self.sets,
                           solver, len(self.rebuild_log["step"]), self.heat_gained,
                           self.disc.domain)

    def keep(self) -> dict[str, np.ndarray]:
        solver = self.solver
        return {"psi": self.phi_on_particles(solver.psi), "T": solver.T[:self.n].copy(),
                "lattice_psi": solver.psi.copy()}

    def snapshot(self, kept: dict) -> dict[str, np.ndarray]:
        """phi and U on the domain particles (every ``m``-th band node)."""
        return {"psi": kept["psi"], "T": kept["T"]}

    def final_fields(self, kept: dict) -> Band3Fields:
        view = self.fields()
        view.psi, view.T, view.lattice_psi = kept["psi"], kept["T"], kept["lattice_psi"]
        return view

    def attrs(self) -> dict:
        return {**self.attrs_built, **self.clock.attrs(),
                "band_rebuild_seconds": float(sum(self.rebuild_log["seconds"])),
                "band_rows_built": int(self.rows.count),
                "fine_heat_feedback_heat": float(self.solver.feedback_heat)}

    def blow_up(self) -> str | None:
        low_high = PHASE_RANGE[self.params.name]
        bad = self.solver.first_bad(low_high)
        if bad == -1:
            return None
        where = (f"band node {bad}, x = {self.lattice.points([bad])[0].round(4).tolist()}, "
                 f"phi = {self.solver.psi[bad]:.4g}" if bad >= 0 else
                 f"particle {-2 - bad}, U = {self.solver.T[-2 - bad]:.4g}")
        return f"{where}; phi must stay in {low_high}"
