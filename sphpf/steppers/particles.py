"""The full-domain particle method: psi and T on every domain particle (Eqs. 37-38, or the
Karma-Rappel model's KR3-KR4), stepped by :class:`sphpf.solvers.sph_pfm.Stepper` at its
operator's stability bound (``dt=auto``) or a checked ``dt``; on a 3D geometry phi and U
of the Karma-Rappel model with the cubic anisotropy (KR1c), or psi and T of Kobayashi's
with Eq. 26's cubic form, stepped by
:class:`sphpf.solvers.sph_pfm3d.Stepper3D` (:func:`check_3d`: what 3D takes)."""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from sphpf import NumericalError
from sphpf.config import fail
from sphpf.discretization import moments3d
from sphpf.discretization.build import discretize
from sphpf.driver.schedule import run_time
from sphpf.geometry import dimension
from sphpf.geometry.solids import AXIS_PLANE_DOMAINS
from sphpf.integrators import Stages, fixed_dt, run_clock
from sphpf.solvers.fd3d import crystal_rotation
from sphpf.solvers.sph_pfm import (
    PHASE_RANGE,
    Stepper,
    choose_dt,
    flux_reflection,
    growth_horizon,
    step_bounds,
)
from sphpf.solvers.sph_pfm3d import (
    ANISOTROPY,
    Stepper3D,
    flux_signs,
    step_bounds3d,
    wall_bits,
)

log = logging.getLogger(__name__)

#: the phase field's and the temperature's symbols in each model's messages
SYMBOLS = {"kobayashi": ("psi", "T"), "karma_rappel": ("phi", "U")}


def time_step(config, bounds) -> tuple[float, int]:
    """The phase-field step and the heat substeps inside it (``solver.heat_substeps``)."""
    dt = fixed_dt(config)
    substeps = config.solver.heat_substeps
    if substeps == "auto":
        substeps = bounds.substeps_for(dt)
    return choose_dt(dt, bounds, config.scene.dt_safety, substeps), substeps


def discretized(stepper, config, problem, stencil: str | None = None):
    """The domain particles' discretization (its ``x``, count ``n`` and ``domain`` set on
    the stepper) and its build seconds; ``stencil``: their weights' moment correction (None:
    ``solver.stencil`` in 3D, plain in 2D)."""
    clock = time.perf_counter()
    three_d = dimension(config.geometry.name) == 3  # the 3D phase field's corrected stencil
    if stencil is None:
        stencil = moments3d.resolved(config.solver.stencil) if three_d else "plain"
    disc = stepper.disc = discretize(config, problem.spacing, stencil)
    stepper.x, stepper.n, stepper.domain = disc.particles.x, len(disc.particles), disc.domain
    return disc, time.perf_counter() - clock


def check_3d(config, params, domain) -> None:
    """What the 3D particle step takes, each refusal naming its key: a model with the cubic
    anisotropy (Karma-Rappel's KR1c, Kobayashi's Eq. 26 in 3D), one heat step per step in
    float64, walls on axis planes."""
    if params.name not in ANISOTROPY:
        fail("model", params.name, f"one of {sorted(ANISOTROPY)} on 3D particles")
    if params.mode != 4:
        fail("model.mode", params.mode, "4 on 3D particles (the cubic anisotropy: KR1c, "
             "Eq. 26 in 3D)")
    if config.solver.heat_substeps != 1:
        fail("solver.heat_substeps", config.solver.heat_substeps, "1 on 3D particles")
    if config.solver.weights != "float64":
        fail("solver.weights", config.solver.weights, "float64 on 3D particles")
    if domain.name not in AXIS_PLANE_DOMAINS:
        fail("geometry", domain.name, f"one of {AXIS_PLANE_DOMAINS} for the phase field on "
             "3D particles (walls on axis planes: the flux's ghost signs)")
    stencil = config.solver.stencil
    if stencil not in ("auto", *moments3d.STENCILS):
        fail("solver.stencil", stencil, " or ".join(("auto", *moments3d.STENCILS)))
    if moments3d.resolved(stencil) != "plain" and (config.particles.distribution != "lattice"
                                                   or config.particles.jitter):
        fail("solver.stencil", stencil, "plain on particles that are not a lattice (the "
             f"moment conditions, auto's {moments3d.AUTO_3D} too, need the lattice's full, "
             "symmetric rows: particles=lattice, jitter 0)")


@dataclass
class ParticleFields:
    """The particles' view for probes (:mod:`sphpf.driver.probes`)."""

    params: object
    x: np.ndarray
    volume: np.ndarray
    psi: np.ndarray
    T: np.ndarray
    psi_all: np.ndarray
    domain: object
    spacing: float
    wall_distance: np.ndarray
    gradient: object
    kind: str = "particles"
    cache: dict = field(default_factory=dict)


class ParticleStepper:
    """psi and T on the domain particles (the stepper protocol of :mod:`sphpf.driver.loop`)."""

    kind = "particles"
    step_errors = ()

    def __init__(self, config, problem, resume: dict | None = None):
        params = self.params = problem.params
        disc, build_seconds = discretized(self, config, problem)
        clock = time.perf_counter()
        psi0, theta0, T0 = problem.initial(disc.domain, self.x)
        three_d = disc.ops.dim == 3
        if three_d:
            check_3d(config, params, disc.domain)
        spectrum = disc.spectrum(growth_horizon(params, run_time(config, problem.t_end)))
        bounds = step_bounds3d(params, spectrum) if three_d else \
            step_bounds(disc.ops, params, spectrum)
        spectrum_seconds = time.perf_counter() - clock
        log.info("%d particles, %d ghosts; %s", self.n, disc.ops.n_points - self.n,
                 bounds.describe())
        dt, substeps = time_step(config, bounds)
        if resume is not None:  # the checkpoint's dt (the spectrum may differ in last bits)
            dt = float(resume["dt"])
        log.info("dt = %.4g with %d heat substeps of %.4g", dt, substeps, dt / substeps)
        if three_d:
            self.solver = Stepper3D(disc.ops, params, psi0, np.full(self.n, T0), dt,
                                    crystal_rotation(params.theta0),
                                    flux_signs(disc.ghosts.x, disc.domain.bbox),
                                    wall_bits(disc.particles.x, disc.domain.bbox),
                                    config.solver.bulk_tolerance)
        else:
            self.solver = Stepper(disc.ops, params, psi0, np.full(self.n, T0), dt, theta0,
                                  substeps, config.solver.weights, config.solver.bulk_tolerance,
                                  flux_reflection(disc.ghosts, disc.domain))
        if resume is not None:
            self.solver.restore(resume)
        self.integrator = config.solver.integrator
        self.clock = run_clock(config, dt, resume)
        self.step_errors = (NumericalError,) if self.clock.adaptive else ()
        self.stages = Stages(self.solver.step, lambda: [self.solver.psi, self.solver.T],
                             self.solver.refill, self._set_dt)
        self._wall_distance = self._gradient = None
        self.volume = disc.particles.volume
        self._attrs = {"dt_bound": float(bounds.limit(substeps)), "solver": "sph_pfm",
                      "heat_substeps": int(substeps), "weights": config.solver.weights,
                      "bulk_tolerance": float(config.solver.bulk_tolerance),
                      "build_seconds": build_seconds, "spectrum_seconds": spectrum_seconds,
                      "growth_screen": float(spectrum.resolution), "particles": int(self.n),
                      "integrator": self.integrator,
                      **disc.refit_attrs(config.kernel.gamma)}
        if three_d:  # the moment correction of its weights (moments3d; 2D: the kernel's)
            self._attrs["stencil"] = moments3d.resolved(config.solver.stencil)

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

    def attrs(self) -> dict:
        return {**self._attrs, **self.clock.attrs()}

    def advance(self, t_stop: float = np.inf) -> None:
        """One step of the integrator (of the clock's length, not past ``t_stop``)."""
        start = self.solver.steps
        self.clock.step(self.stages, t_stop)
        self.solver.steps = start + 1

    def _set_dt(self, dt: float) -> None:
        self.solver.dt = dt

    def state(self) -> dict[str, np.ndarray]:
        return {**self.solver.state(), **self.clock.state()}

    def fields(self) -> ParticleFields:
        if self._wall_distance is None:
            self._wall_distance = self.disc.domain.distance_to_boundary(self.x)
        n = self.n
        return ParticleFields(self.params, self.x, self.disc.particles.volume,
                              self.solver.psi[:n], self.solver.T[:n], self.solver.psi,
                              self.disc.domain, self.disc.particles.spacing,
                              self._wall_distance, self.gradient)

    def gradient(self) -> list[np.ndarray]:
        """Eq. 19 of psi on the domain particles as sparse products:
        ``grad f_i = sum_j f_j dN_ij - f_i sum_j dN_ij`` (ghosts included)."""
        if self._gradient is None:
            ops = self.disc.ops
            shape = (self.n, ops.n_points)
            matrices = [sp.csr_matrix((w, ops.indices, ops.indptr), shape=shape)
                        for w in ops.derivatives()]
            self._gradient = [(g, np.asarray(g.sum(axis=1)).ravel()) for g in matrices]
        psi = self.solver.psi
        return [g @ psi - row_sum * psi[:self.n] for g, row_sum in self._gradient]

    def keep(self) -> dict[str, np.ndarray]:
        return {"psi": self.solver.psi[:self.n].copy(), "T": self.solver.T[:self.n].copy()}

    def snapshot(self, kept: dict) -> dict[str, np.ndarray]:
        return kept

    def final_fields(self, kept: dict) -> ParticleFields:
        """The view of a kept state (the last good one), for the result's final outputs."""
        view = self.fields()
        view.psi, view.T = kept["psi"], kept["T"]
        return view

    def blow_up(self) -> str | None:
        i = self.solver.first_bad_particle()
        if i < 0:
            return None
        phase, heat = SYMBOLS[self.params.name]
        return (f"{phase} = {self.solver.psi[i]:.4g}, {heat} = {self.solver.T[i]:.4g} at "
                f"particle {i}, x = {self.x[i].round(4).tolist()}; {phase} must stay in "
                f"{PHASE_RANGE[self.params.name]}")
