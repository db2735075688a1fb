"""The finite-difference baseline (``solver=fd``): psi and T on a cell-centred grid of
spacing ``particles.spacing`` over the domain's bounding box (square domains), mirrored
ghost cells for zero flux, explicit steps of :func:`sphpf.solvers.fd.step` (5- or 9-point
Laplacian, ``solver.laplacian``) at the scheme's explicit bound (``dt=auto``) or a checked
``dt``. One orientation (``model.theta0``) for the whole grid."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from sphpf import ConfigError, NumericalError
from sphpf.discretization.components import build_domain
from sphpf.integrators import Stages, fixed_dt, run_clock
from sphpf.solvers import fd
from sphpf.solvers.sph_pfm import PHASE_RANGE
from sphpf.steppers.particles import SYMBOLS

log = logging.getLogger(__name__)


@dataclass
class GridFields:
    """The grid's view for probes (:mod:`sphpf.driver.probes`)."""

    params: object
    x: np.ndarray
    volume: np.ndarray
    psi: np.ndarray
    T: np.ndarray
    grid: fd.Grid
    state: fd.State
    field: np.ndarray
    domain: object
    kind: str = "grid"
    cache: dict = field(default_factory=dict)


class GridStepper:
    """psi and T on the grid's cells (the stepper protocol of :mod:`sphpf.driver.loop`)."""

    kind = "grid"
    step_errors = ()

    def __init__(self, config, problem, resume: dict | None = None):
        params = self.params = problem.params
        self.laplacian, self.integrator = config.solver.laplacian, config.solver.integrator
        self.domain = build_domain(config)
        self.dx = dx = problem.spacing
        (x0, y0), (x1, y1) = self.domain.bbox
        nx, ny = int(round((x1 - x0) / dx)), int(round((y1 - y0) / dx))
        self.grid = fd.Grid(nx, ny, dx, x0, y0)
        X, Y = np.meshgrid(self.grid.x, self.grid.y)
        self.x = np.column_stack([X.ravel(), Y.ravel()])
        psi0, theta0, T0 = problem.initial(self.domain, self.x)
        if theta0 is not None and np.ptp(theta0) > 0:
            raise ConfigError("solver=fd has one orientation (model.theta0): scene=multi_seed "
                              "with its own orientation per seed needs solver=sph_pfm")
        self.fd_state = fd.new_state(psi0.reshape(ny, nx), np.full((ny, nx), T0))
        limits = fd.stable_dt(params, dx, self.laplacian)
        dt = fixed_dt(config)
        self.dt = config.scene.dt_safety * limits["dt_max"] if dt == "auto" else float(dt)
        if resume is not None:
            self.dt = float(resume["dt"])
            self.fd_state.psi[:], self.fd_state.T[:] = resume["psi"], resume["T"]
            self.fd_state.step = int(resume["step"])
        self.clock = run_clock(config, self.dt, resume)
        self.step_dt = self.dt  # the step Euler's stages take (the adaptive clock's trial)
        self.step_errors = (NumericalError,) if self.clock.adaptive else ()
        self.stages = Stages(self._euler, lambda: [self.fd_state.psi, self.fd_state.T],
                             self._fill_ghosts, self._set_dt)
        self.fd_state.t = self.t
        try:
            fd.check_dt(params, dx, self.dt, self.laplacian)
        except ConfigError as err:
            raise ConfigError(str(err).replace("take dt <", "use dt=auto or dt <")) from err
        # the blow-up guard's T range: latent heat moves T by at most latent_heat |dpsi| from
        # its initial value (the enthalpy's maximum principle), one more unit of slack
        slack = getattr(params, "latent_heat", 0.0) + 1.0
        self.T_range = (T0 - slack, T0 + slack)
        self.volume = np.full(len(self.x), dx**2)
        self._attrs = {"dt_bound": float(limits["dt_max"]), "solver": "fd",
                      "fd_laplacian": int(self.laplacian), "cells": int(nx * ny),
                       "integrator": self.integrator}
        log.info("%d x %d cells of %g, dt = %.4g (bound %.4g)", nx, ny, dx, self.dt,
                 limits["dt_max"])

    @property
    def steps(self) -> int:
        return self.fd_state.step

    @property
    def t(self) -> float:
        return self.clock.time(self.fd_state.step, self.dt)

    def attrs(self) -> dict:
        return {**self._attrs, **self.clock.attrs()}

    def advance(self, t_stop: float = np.inf) -> None:
        """One step of the integrator (of the clock's length, not past ``t_stop``)."""
        state = self.fd_state
        start = state.step
        self.clock.step(self.stages, t_stop)
        state.step = start + 1
        state.t = self.t

    def _set_dt(self, dt: float) -> None:
        self.step_dt = dt

    def _euler(self) -> None:
        fd.step(self.fd_state, self.params, self.dx, self.step_dt, self.laplacian)

    def _fill_ghosts(self) -> None:
        fd.fill_mirror_ghosts(self.fd_state.psi)
        fd.fill_mirror_ghosts(self.fd_state.T)

    def state(self) -> dict[str, np.ndarray]:
        state = self.fd_state
        return {"psi": state.psi, "T": state.T, "step": np.array(state.step),
                "dt": np.array(self.dt), **self.clock.state()}

    def fields(self) -> GridFields:
        psi = self.fd_state.psi_interior
        return GridFields(self.params, self.x, self.volume, psi.ravel(),
                          self.fd_state.T_interior.ravel(), self.grid, self.fd_state, psi,
                          self.domain)

    def keep(self) -> dict[str, np.ndarray]:
        return {"psi": self.fd_state.psi_interior.ravel().copy(),
                "T": self.fd_state.T_interior.ravel().copy()}

    def snapshot(self, kept: dict) -> dict[str, np.ndarray]:
        return kept

    def final_fields(self, kept: dict) -> GridFields:
        view = self.fields()
        view.psi, view.T = kept["psi"], kept["T"]
        view.field = kept["psi"].reshape(self.grid.ny, self.grid.nx)
        return view

    def worst_cell(self) -> tuple | None:
        """The index of the worst cell (a non-finite value first) outside the phase's range
        or the T range, or None (the 2D and 3D grids' blow-up guard alike)."""
        psi, T = self.fd_state.psi_interior, self.fd_state.T_interior
        low, high = PHASE_RANGE[self.params.name]
        with np.errstate(invalid="ignore"):
            excess = np.maximum.reduce([low - psi, psi - high, self.T_range[0] - T,
                                        T - self.T_range[1]])
        excess = np.where(np.isfinite(psi) & np.isfinite(T), excess, np.inf)
        if not np.any(excess > 0):
            return None
        return np.unravel_index(np.argmax(excess), excess.shape)

    def blow_up(self) -> str | None:
        """The worst cell (:meth:`worst_cell`) described, or None."""
        worst = self.worst_cell()
        if worst is None:
            return None
        j, i = worst
        psi, T = self.fd_state.psi_interior, self.fd_state.T_interior
        low, high = PHASE_RANGE[self.params.name]
        phase, heat = SYMBOLS[self.params.name]
        return (f"{phase} = {psi[j, i]:.6g}, {heat} = {T[j, i]:.6g} at cell (i={i}, j={j}), "
                f"x = {self.grid.x[i]:.6g}, y = {self.grid.y[j]:.6g} ({phase} must stay in "
                f"{(low, high)}, {heat} in [{self.T_range[0]:.6g}, {self.T_range[1]:.6g}])")
