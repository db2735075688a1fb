"""The SPH-PFM particle solver for Kobayashi's model (paper Eqs. 37-38, DESIGN notes 1-6).

On fixed particles with interpolants built once, one explicit Euler step is

    grad psi_i   = sum_j (psi_j - psi_i) grad N_ij                       (Eq. 19)
    theta_i      = atan2(psi_y, psi_x), eps_i, eps'_i                    (Eqs. 26-27)
    a_i = eps eps' psi_y,  b_i = eps eps' psi_x
    tau dpsi/dt  = sum_j (c_i + c_j)/2 L_ij (psi_j - psi_i)   c = eps^2  (Eq. 37, note 2)
                   - sum_j (a_j - a_i) dN_ij/dx + sum_j (b_j - b_i) dN_ij/dy   (note 3)
                   + psi (1 - psi)(psi - 1/2 + m(T))                     (note 4: 1/tau)
    T^{n+1}      = T^n + dt sum_j (k_i + k_j)/2 L_ij (T_j - T_i) + K (psi^{n+1} - psi^n)
                                                                          (Eq. 38, notes 1, 4)

with ``L_ij`` the Laplacian weights (Brookshaw's Eq. 22 or their corrected form) and
``k`` Eq. 32's conductivity. Domain particles are rows ``0..n-1`` of every point array;
ghost particles follow, their values a sparse map of domain values (``G``: parent copy,
Eq. 90, or mirror interpolation), refreshed after every update. The kernels are Numba,
parallel over particles, and allocate nothing per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from sphpf import ConfigError, NumericalError
from sphpf.models.kobayashi import (
    T_EQ,
    KobayashiParams,
    anisotropy,
    conductivity,
    latent_heat_feedback,
    phase_field_increment,
)
from sphpf.operators import ParticleOperators
from sphpf.stability import forward_euler_report

PSI_RANGE = (-0.1, 1.1)


@dataclass(frozen=True)
class StepBounds:
    laplacian_dt: float  # forward-Euler bound of the unit Laplacian with ghosts
    growing: bool  # the Laplacian has modes that grow at any dt
    max_real: float
    heat: float  # heat-equation limit
    phase_field: float  # Eq. 29 limit
    dt_max: float

    def describe(self) -> str:
        return (f"explicit limits: heat dt < {self.heat:.4g}, phase field dt < "
                f"{self.phase_field:.4g} (from the operator's spectrum)")


def step_bounds(ops: ParticleOperators, params: KobayashiParams) -> StepBounds:
    """Stable explicit dt from the actual weights (DESIGN note 8).

    ``rho`` is the spectral bound of the folded unit Laplacian (``2 / dt_max`` of its
    forward-Euler report).

    Heat: ``2 / (rho k_max + f)`` with ``f`` the latent heat's feedback on T through the
    driving force (:func:`sphpf.models.kobayashi.latent_heat_feedback`, shared with FD); the
    plain limit ``2 / (rho k_max)`` lets the interface growth go wrong without a blow-up.

    Phase field: the cross terms of Eq. 29 are second derivatives with coefficient
    ``eps eps'``, so they are bounded like a Laplacian of that coefficient:
    ``2 tau / (rho (eps_max^2 + eps_max eps'_max) + (1 + alpha)/2)``. (A Gershgorin bound
    through the first-derivative weights, as for FD, is far too pessimistic for near-flat RBF
    weights, whose absolute row sums are large.)
    """
    report = forward_euler_report(ops.folded_laplacian())
    rho = 2.0 / report.dt_max if np.isfinite(report.dt_max) else 0.0
    heat = 2.0 / (rho * params.conductivity_max + latent_heat_feedback(params))
    rate = (rho * (params.eps_max**2 + params.eps_max * params.deps_max)
            + 0.5 * (1.0 + params.alpha))
    phase_field = 2.0 * params.tau / rate
    return StepBounds(report.dt_max, report.growing, report.max_real, heat, phase_field,
                      min(heat, phase_field))


def choose_dt(dt, bounds: StepBounds, safety: float = 0.9) -> float:
    """``dt = 'auto'`` takes ``safety`` x the bound; a number above the bound is refused."""
    if bounds.growing:
        raise NumericalError(
            f"the Laplacian operator has modes that grow at any dt (max Re(lambda) = "
            f"{bounds.max_real:.3g}): choose another kernel, kernel.h or kernel.laplacian "
            "(uniform random particles: relax them, e.g. particles.relax=10)")
    if dt == "auto":
        return safety * bounds.dt_max
    if dt >= bounds.dt_max:
        raise ConfigError(f"dt = {dt:g} is not allowed: above the stability bound "
                          f"dt < {bounds.dt_max:.4g} ({bounds.describe()}); use dt=auto")
    return float(dt)


@njit(cache=True, parallel=True)
def fill_ghosts(field, n_domain, ghost_indptr, ghost_indices, ghost_weights):
    """``field[n_domain + g] = sum_p G_gp field[p]`` (Eq. 90 for a parent map)."""
    for g in prange(ghost_indptr.shape[0] - 1):
        acc = 0.0
        for p in range(ghost_indptr[g], ghost_indptr[g + 1]):
            acc += ghost_weights[p] * field[ghost_indices[p]]
        field[n_domain + g] = acc


@njit(cache=True, parallel=True)
def _coefficients(psi, n_domain, indptr, indices, dNdx, dNdy, eps_bar, delta, mode, theta0,
                  eps2, a, b):
    """eps^2 and the anisotropy products a = eps eps' psi_y, b = eps eps' psi_x.

    ``theta0`` is per particle: several grains each keep their own orientation."""
    for i in prange(n_domain):
        gx = 0.0
        gy = 0.0
        psi_i = psi[i]
        for p in range(indptr[i], indptr[i + 1]):
            d = psi[indices[p]] - psi_i
            gx += d * dNdx[p]
            gy += d * dNdy[p]
        theta = math.atan2(gy, gx)  # atan2(0, 0) = 0: no direction where psi is flat
        eps, deps = anisotropy(theta, eps_bar, delta, mode, theta0[i])
        eps2[i] = eps * eps
        a[i] = eps * deps * gy
        b[i] = eps * deps * gx


@njit(cache=True, parallel=True)
def _advance(psi, T, n_domain, indptr, indices, dNdx, dNdy, lap, eps2, a, b, dt, tau, alpha,
             gamma0, latent_heat, k_liquid, k_solid, psi_new, T_new):
    for i in prange(n_domain):
        psi_i = psi[i]
        T_i = T[i]
        c_i = eps2[i]
        k_i = conductivity(psi_i, k_liquid, k_solid)
        diffusion = 0.0
        cross = 0.0
        heat = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            diffusion += 0.5 * (c_i + eps2[j]) * lap[p] * (psi[j] - psi_i)
            cross += -(a[j] - a[i]) * dNdx[p] + (b[j] - b[i]) * dNdy[p]
            k_j = conductivity(psi[j], k_liquid, k_solid)
            heat += 0.5 * (k_i + k_j) * lap[p] * (T[j] - T_i)
        increment = phase_field_increment(diffusion, cross, psi_i, T_i, dt, tau, alpha,
                                          gamma0, T_EQ)
        psi_new[i] = psi_i + increment
        T_new[i] = T_i + dt * heat + latent_heat * increment


@njit(cache=True)
def _first_bad(psi, T, n_domain, psi_low, psi_high):
    for i in range(n_domain):
        if not (psi_low <= psi[i] <= psi_high) or not math.isfinite(T[i]):
            return i
    return -1


class Stepper:
    """Explicit Euler for (psi, T) on particles; buffers allocated once.

    ``theta0`` (per domain particle, radians) overrides ``params.theta0``, e.g. for several
    seeds with their own orientation."""

    def __init__(self, ops: ParticleOperators, params: KobayashiParams, psi0: np.ndarray,
                 T0: np.ndarray, dt: float, theta0: np.ndarray | None = None):
        n, total = ops.n_domain, ops.n_points
        self.ops, self.params, self.dt = ops, params, float(dt)
        self.theta0 = np.full(n, params.theta0) if theta0 is None else \
            np.ascontiguousarray(theta0, dtype=np.float64)
        self.psi = np.zeros(total)
        self.T = np.zeros(total)
        self.psi[:n] = psi0
        self.T[:n] = T0
        self._psi_new = np.zeros(total)
        self._T_new = np.zeros(total)
        self._eps2 = np.zeros(total)
        self._a = np.zeros(total)
        self._b = np.zeros(total)
        self.steps = 0
        for field in (self.psi, self.T):
            self._fill(field)

    def _fill(self, field):
        ops = self.ops
        fill_ghosts(field, ops.n_domain, ops.ghost_indptr, ops.ghost_indices, ops.ghost_weights)

    def step(self) -> None:
        ops, p = self.ops, self.params
        n = ops.n_domain
        _coefficients(self.psi, n, ops.indptr, ops.indices, ops.dNdx, ops.dNdy, p.eps_bar,
                      p.delta, float(p.mode), self.theta0, self._eps2, self._a, self._b)
        for field in (self._eps2, self._a, self._b):
            self._fill(field)
        _advance(self.psi, self.T, n, ops.indptr, ops.indices, ops.dNdx, ops.dNdy,
                 ops.laplacian, self._eps2, self._a, self._b, self.dt, p.tau, p.alpha,
                 p.gamma0, p.latent_heat, p.conductivity_liquid, p.conductivity_solid,
                 self._psi_new, self._T_new)
        self.psi, self._psi_new = self._psi_new, self.psi
        self.T, self._T_new = self._T_new, self.T
        self._fill(self.psi)
        self._fill(self.T)
        self.steps += 1

    def state(self) -> dict[str, np.ndarray]:
        """The arrays that determine every later step (domain and ghost values, the step
        count and dt): what a checkpoint holds."""
        return {"psi": self.psi, "T": self.T, "steps": np.array(self.steps),
                "dt": np.array(self.dt)}

    def restore(self, state: dict[str, np.ndarray]) -> None:
        """Continue from :meth:`state` (of a stepper on the same operators)."""
        if state["psi"].shape != self.psi.shape:
            raise ValueError(f"a state of {state['psi'].shape[0]} points does not fit "
                             f"{self.psi.shape[0]} points")
        self.psi[:] = state["psi"]
        self.T[:] = state["T"]
        self.steps, self.dt = int(state["steps"]), float(state["dt"])

    def first_bad_particle(self) -> int:
        """Index of a particle outside the admissible range (-1 if none)."""
        return int(_first_bad(self.psi, self.T, self.ops.n_domain, *PSI_RANGE))
