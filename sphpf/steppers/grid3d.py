"""The 3D finite-difference baseline (``solver=fd`` on a 3D geometry): phi and U of the
Karma-Rappel model, or psi and T of Kobayashi's (its update picked by the parameters' name,
:data:`sphpf.solvers.fd3d.MODEL_STEPS`), on a cell-centred grid of spacing
``particles.spacing`` over the domain's bounding box (a box or the octant: every face a
mirror), explicit steps of :func:`sphpf.solvers.fd3d.step` (7- or 19-point Laplacian,
``solver.laplacian``) at the scheme's explicit bound (``dt=auto``) or a checked ``dt``.
The crystal is turned by ``model.theta0`` about z (:func:`sphpf.solvers.fd3d.crystal_rotation`)."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from sphpf import ConfigError, NumericalError
from sphpf.discretization.components import build_domain
from sphpf.integrators import Stages, fixed_dt, run_clock
from sphpf.solvers import fd3d
from sphpf.solvers.sph_pfm import PHASE_RANGE
from sphpf.steppers.grid import GridStepper
from sphpf.steppers.particles import SYMBOLS

log = logging.getLogger(__name__)


@dataclass
class Grid3Fields:
    """The 3D grid's view for probes (:mod:`sphpf.driver.probes`): ``field`` is phi on the
    cells, ``(nz, ny, nx)``, ``state`` the padded fields."""

    params: object
    x: np.ndarray
    volume: np.ndarray
    psi: np.ndarray
    T: np.ndarray
    grid: fd3d.Grid3
    state: fd3d.State3
    field: np.ndarray
    domain: object
    kind: str = "grid3d"
    cache: dict = field(default_factory=dict)


class Grid3Stepper(GridStepper):
    """phi and U on the 3D grid's cells (the stepper protocol of :mod:`sphpf.driver.loop`);
    the clock, the steps and what a checkpoint or a result keeps are the 2D grid's."""

    kind = "grid3d"
    step_errors = ()

    def __init__(self, config, problem, resume: dict | None = None):
        params = self.params = problem.params
        if getattr(params, "name", None) not in fd3d.MODEL_STEPS:
            raise ConfigError(f"model = {params.name!r} is not allowed for solver=fd in 3D: "
                              f"one of {sorted(fd3d.MODEL_STEPS)}")
        if params.mode != 4:
            raise ConfigError(f"model.mode = {params.mode!r} is not allowed for solver=fd in "
                              "3D: 4 (the cubic anisotropy: KR1c, Eq. 26 in 3D)")
        self.laplacian = fd3d.STENCIL_3D.get(config.solver.laplacian, config.solver.laplacian)
        self.integrator = config.solver.integrator
        fd3d.check_laplacian(self.laplacian)
        self.domain = build_domain(config)
        self.dx = dx = problem.spacing
        lower, upper = self.domain.bbox
        counts = [int(round((upper[k] - lower[k]) / dx)) for k in range(3)]
        self.grid = fd3d.Grid3(*counts, dx, tuple(float(v) for v in lower))
        self.x = self.grid.centres()
        phi0, _, U0 = problem.initial(self.domain, self.x)
        self.rotation = fd3d.crystal_rotation(params.theta0)
        self.fd_state = fd3d.new_state(phi0.reshape(self.grid.shape),
                                       np.full(self.grid.shape, U0))
        self.unit = fd3d.ones_like(self.fd_state)
        self._set_up_clock(config, resume)
        # the blow-up guard's U range: the latent heat moves U by at most |dphi| / 2 <= 1;
        # Kobayashi's T by at most latent_heat |dpsi| (the 2D grid's slack)
        slack = getattr(params, "latent_heat", 1.0) + 1.0
        self.T_range = (U0 - slack, U0 + slack)
        self.volume = np.full(len(self.x), dx**3)
        self._attrs.update({"solver": "fd", "fd_laplacian": int(self.laplacian),
                            "cells": int(np.prod(counts)), "integrator": self.integrator})
        log.info("%d x %d x %d cells of %g, dt = %.4g (bound %.4g)", *counts, dx, self.dt,
                 self._attrs["dt_bound"])

    def _set_up_clock(self, config, resume) -> None:
        """dt (``auto``: ``scene.dt_safety`` of the bound), the clock, the Euler stages;
        ``resume``: a checkpoint's fields and step."""
        limits = fd3d.stable_dt(self.params, self.dx, self.laplacian)
        dt = fixed_dt(config)
        self.dt = config.scene.dt_safety * limits["dt_max"] if dt == "auto" else float(dt)
        state = self.fd_state
        if resume is not None:
            self.dt = float(resume["dt"])
            state.psi[:], state.T[:] = resume["psi"], resume["T"]
            state.step = int(resume["step"])
        self.clock = run_clock(config, self.dt, resume)
        self.step_dt = self.dt
        self.step_errors = (NumericalError,) if self.clock.adaptive else ()
        self.stages = Stages(self._euler, lambda: [self.fd_state.psi, self.fd_state.T],
                             self._fill_ghosts, self._set_dt)
        state.t = self.t
        try:
            fd3d.check_dt(self.params, self.dx, self.dt, self.laplacian)
        except ConfigError as err:
            raise ConfigError(str(err).replace("take dt <", "use dt=auto or dt <")) from err
        self._attrs = {"dt_bound": float(limits["dt_max"])}

    def _euler(self) -> None:
        fd3d.step(self.fd_state, self.params, self.dx, self.step_dt, self.laplacian,
                  self.rotation, self.unit)

    def _fill_ghosts(self) -> None:
        fd3d.fill_mirror_ghosts(self.fd_state.psi)
        fd3d.fill_mirror_ghosts(self.fd_state.T)

    def fields(self) -> Grid3Fields:
        phi = self.fd_state.psi_interior
        return Grid3Fields(self.params, self.x, self.volume, phi.ravel(),
                           self.fd_state.T_interior.ravel(), self.grid, self.fd_state, phi,
                           self.domain)

    def final_fields(self, kept: dict) -> Grid3Fields:
        view = self.fields()
        view.psi, view.T = kept["psi"], kept["T"]
        view.field = kept["psi"].reshape(self.grid.shape)
        return view

    def blow_up(self) -> str | None:
        """The worst cell (a non-finite value first) outside phi's or U's range, or None."""
        worst = self.worst_cell()
        if worst is None:
            return None
        k, j, i = worst
        phi, U = self.fd_state.psi_interior, self.fd_state.T_interior
        low, high = PHASE_RANGE[self.params.name]
        p, u = SYMBOLS[self.params.name]
        x, y, z = (self.grid.axis(a)[n] for a, n in enumerate((i, j, k)))
        return (f"{p} = {phi[k, j, i]:.6g}, {u} = {U[k, j, i]:.6g} at cell (i={i}, j={j}, "
                f"k={k}), x = {x:.6g}, y = {y:.6g}, z = {z:.6g} ({p} must stay in "
                f"{(low, high)}, {u} in [{self.T_range[0]:.6g}, {self.T_range[1]:.6g}])")
