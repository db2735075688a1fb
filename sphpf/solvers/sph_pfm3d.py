"""The particle step of Karma and Rappel's model in 3D (:mod:`sphpf.models.karma_rappel`,
(KR1c), (KR3), (KR4)) on every domain particle, the 3D counterpart of the 2D particle
solver's (:mod:`sphpf.solvers.sph_pfm`) with the flux form of the 3D grid's
(:mod:`sphpf.solvers.fd3d`). One explicit Euler step from the old fields::

    grad phi_i   = sum_j (phi_j - phi_i) grad N_ij                        (Eq. 19, 3 rows)
    W_i, A_i     = (KR1c) of R grad phi_i, A taken back to the lab: R^T A   (cubic_anisotropy)
    tau(n_i) dphi/dt = sum_j (W^2_i + W^2_j)/2 L_ij (phi_j - phi_i)        (note 2's form)
                       + sum_j (A_j - A_i) . grad N_ij                      (div A, Eq. 19)
                       + phi - phi^3 - lambda U (1 - phi^2)^2               (KR3)
    U^{n+1}      = U^n + dt D sum_j L_ij (U_j - U_i) + (phi^{n+1} - phi^n) / 2    (KR4)

with ``tau(n) = tau0 W^2 / W0^2`` (KR1), ``L_ij`` the Laplacian weights and ``R`` the
rotation taking lab vectors to the crystal's frame (:func:`sphpf.solvers.fd3d.crystal_rotation`).

Ghosts: phi, U and W^2 are even across a wall (the ghost map G of the discretization);
the flux ``A`` is a vector whose normal component is odd across a wall (as the grid's
``A_x`` across the x faces): a ghost's ``A`` is ``S G A`` with ``S`` the sign of each
component, -1 along each axis the ghost lies beyond the domain's box (walls that are axis
planes: the box and the octant; :func:`flux_signs`).

Kobayashi's model (:mod:`sphpf.models.kobayashi`, Eq. 26 cubic in 3D, Eq. 29 in divergence
form, Eqs. 31-32) takes the same coefficient pass with ``W0 -> eps_bar``, ``eps4 -> delta``
(:func:`coefficients3d` then holds ``eps^2`` and the lab-frame ``|grad psi|^2 eps
deps/d(grad psi)``, as the 3D grid's :func:`sphpf.solvers.fd3d._coefficients` does) and its
own update (:func:`advance3d_kobayashi`)::

    tau dpsi/dt  = sum_j (eps^2_i + eps^2_j)/2 L_ij (psi_j - psi_i)
                   + sum_j (A_j - A_i) . grad N_ij + psi (1 - psi) (psi - 1/2 + m(T))  (Eq. 29)
    T^{n+1}      = T^n + dt sum_j (k_i + k_j)/2 L_ij (T_j - T_i) + K (psi^{n+1} - psi^n)  (Eq. 31)

with tau constant, ``m(T)`` of Eq. 25 and ``k(psi)`` of Eq. 32 (psi's ghosts give the
ghosts' k). :class:`Stepper3D` picks the pair by the parameters' model name
(:data:`ANISOTROPY`, :meth:`Stepper3D.step`), :func:`step_bounds3d` the model's cubic limits
(:data:`sphpf.solvers.fd3d.DT_LIMITS`).

The kernels are Numba over arrays (``cache=True``, float64, one signature each), loops over
the particles (``prange``) writing into preallocated buffers. No bulk shortcut (the 2D
solver's level rows and blocks): every particle takes the full sums each step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from sphpf import ConfigError
from sphpf.models import karma_rappel, kobayashi
from sphpf.models.karma_rappel import KarmaRappelParams, cubic_anisotropy
from sphpf.models.kobayashi import KobayashiParams
from sphpf.operators import ParticleOperators
from sphpf.solvers.fd3d import DT_LIMITS
from sphpf.solvers.sph_pfm import WELLS, GhostedFields, StepBounds
from sphpf.solvers.sph_pfm_kernels import _snapped_increment
from sphpf.stability import StabilityReport

#: Each model's ``(eps4, W0)`` of (KR1c) by its name: Karma-Rappel's own, Kobayashi's cubic
#: Eq. 26 with ``eps4 = delta``, ``W0 = eps_bar`` (module docstring)
ANISOTROPY = {"karma_rappel": lambda p: (p.eps4, p.W0),
              "kobayashi": lambda p: (float(p.delta), float(p.eps_bar))}


def flux_signs(ghost_x: np.ndarray, bbox: np.ndarray) -> np.ndarray:
    """``(n_ghost, 3)`` signs of a ghost's flux components: -1 along each axis on which the
    ghost lies outside the box ``bbox = [lower, upper]`` (it is mirrored across that wall),
    else +1."""
    lower, upper = np.asarray(bbox[0], float), np.asarray(bbox[1], float)
    tolerance = 1e-9 * float(np.max(upper - lower))
    outside = (ghost_x < lower - tolerance) | (ghost_x > upper + tolerance)
    return np.where(outside, -1.0, 1.0)


def wall_bits(x: np.ndarray, bbox: np.ndarray) -> np.ndarray:
    """``(n,)`` uint8: the box walls each point lies on, a bit per axis (1: x, 2: y, 4: z),
    as the 3D band's nodes carry them (:mod:`sphpf.discretization.band3d`)."""
    lower, upper = np.asarray(bbox[0], float), np.asarray(bbox[1], float)
    tolerance = 1e-9 * float(np.max(upper - lower))
    on_wall = (np.abs(x - lower) <= tolerance) | (np.abs(x - upper) <= tolerance)
    return (on_wall @ np.array([1, 2, 4])).astype(np.uint8)


@njit(cache=True)
def wall_tangential(gx, gy, gz, on_wall):
    """The gradient with its components normal to the walls ``on_wall`` (:func:`wall_bits`)
    set to 0, as phi's even extension across them makes them."""
    if on_wall & 1:
        gx = 0.0
    if on_wall & 2:
        gy = 0.0
    if on_wall & 4:
        gz = 0.0
    return gx, gy, gz


@njit(cache=True, parallel=True)
def fill_ghost_flux(flux, n_domain, ghost_indptr, ghost_indices, ghost_weights, signs):
    """``flux[n_domain + g, k] = signs[g, k] sum_p G_gp flux[p, k]``."""
    for g in prange(ghost_indptr.shape[0] - 1):
        acc0 = 0.0
        acc1 = 0.0
        acc2 = 0.0
        for p in range(ghost_indptr[g], ghost_indptr[g + 1]):
            j = ghost_indices[p]
            w = ghost_weights[p]
            acc0 += w * flux[j, 0]
            acc1 += w * flux[j, 1]
            acc2 += w * flux[j, 2]
        flux[n_domain + g, 0] = signs[g, 0] * acc0
        flux[n_domain + g, 1] = signs[g, 1] * acc1
        flux[n_domain + g, 2] = signs[g, 2] * acc2


@njit(cache=True, inline="always")
def crystal_flux(gx, gy, gz, R, eps4, W0):
    """``(W^2, R^T A)`` of (KR1c) at one point from the lab-frame gradient ``(gx, gy, gz)``:
    the gradient taken to the crystal's frame by ``R``, :func:`cubic_anisotropy` there, the
    flux taken back to the lab. The pointwise piece of every 3D Karma-Rappel step (the
    particles' :func:`coefficients3d`, the 3D band's)."""
    c0 = R[0, 0] * gx + R[0, 1] * gy + R[0, 2] * gz  # crystal frame
    c1 = R[1, 0] * gx + R[1, 1] * gy + R[1, 2] * gz
    c2 = R[2, 0] * gx + R[2, 1] * gy + R[2, 2] * gz
    W, a0, a1, a2 = cubic_anisotropy(c0, c1, c2, eps4, W0)
    return (W * W, R[0, 0] * a0 + R[1, 0] * a1 + R[2, 0] * a2,  # back: R^T A
            R[0, 1] * a0 + R[1, 1] * a1 + R[2, 1] * a2,
            R[0, 2] * a0 + R[1, 2] * a1 + R[2, 2] * a2)


@njit(cache=True, parallel=True)
def coefficients3d(phi, n_domain, indptr, indices, dNdx, dNdy, dNdz, walls, eps4, W0,
                   rotation, W2, flux):
    """``W2[i] = W(n_i)^2`` and ``flux[i] = R^T A(R grad phi_i)`` of (KR1c) with Eq. 19's
    gradient, at every domain particle. On a wall (``walls[i]``, :func:`wall_bits`) the
    wall-normal component is 0, as phi's even extension makes it: the mirror ghosts give it
    to round-off only, and at a box corner, where every component vanishes, a round-off
    gradient's direction would set W(n) anywhere in its range (the 3D band's finding; on
    the particles, with exact mirror values, it broke x <-> y <-> z by 2e-6 in the tip)."""
    R = rotation
    for i in prange(n_domain):
        phi_i = phi[i]
        gx = 0.0
        gy = 0.0
        gz = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            d = phi[indices[p]] - phi_i
            gx += d * dNdx[p]
            gy += d * dNdy[p]
            gz += d * dNdz[p]
        gx, gy, gz = wall_tangential(gx, gy, gz, walls[i])
        W2[i], flux[i, 0], flux[i, 1], flux[i, 2] = crystal_flux(gx, gy, gz, R, eps4, W0)


@njit(cache=True, parallel=True)
def advance3d(phi, U, n_domain, indptr, indices, dNdx, dNdy, dNdz, lap, W2, flux, dt, tau0,
              W0, coupling, diffusivity, bulk_low, bulk_high, bulk_tolerance, phi_new, U_new):
    """(KR3) and (KR4) over ``dt`` from the old fields (module docstring) into ``phi_new``,
    ``U_new``; a new phi within ``bulk_tolerance`` of a well is set to it (as in 2D)."""
    for i in prange(n_domain):
        phi_i = phi[i]
        U_i = U[i]
        c_i = W2[i]
        A0, A1, A2 = flux[i, 0], flux[i, 1], flux[i, 2]
        diffusion = 0.0
        div_A = 0.0
        heat = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            diffusion += (c_i + W2[j]) * lap[p] * (phi[j] - phi_i)
            div_A += ((flux[j, 0] - A0) * dNdx[p] + (flux[j, 1] - A1) * dNdy[p]
                      + (flux[j, 2] - A2) * dNdz[p])
            heat += lap[p] * (U[j] - U_i)
        dphi = karma_rappel.phase_field_increment(0.5 * diffusion, div_A, phi_i, U_i, c_i, dt,
                                                  tau0, W0, coupling)
        dphi = _snapped_increment(phi_i, dphi, bulk_low, bulk_high, bulk_tolerance)
        phi_new[i] = phi_i + dphi
        U_new[i] = U_i + karma_rappel.temperature_increment(heat, dphi, dt, diffusivity)


@njit(cache=True, parallel=True)
def advance3d_kobayashi(psi, T, n_domain, indptr, indices, dNdx, dNdy, dNdz, lap, eps2, flux,
                        dt, tau, alpha, gamma0, T_eq, latent_heat, k_liquid, k_solid, bulk_low,
                        bulk_high, bulk_tolerance, psi_new, T_new):
    """Eq. 29 in divergence form and Eq. 31 over ``dt`` from the old fields (module
    docstring) into ``psi_new``, ``T_new``: :func:`advance3d`'s sums with ``eps2`` for
    ``W^2``, Eq. 32's ``(k_i + k_j) / 2`` on T's pairs and Kobayashi's pointwise increments;
    a new psi within ``bulk_tolerance`` of 0 or 1 is set to it (as in 2D)."""
    for i in prange(n_domain):
        psi_i = psi[i]
        T_i = T[i]
        c_i = eps2[i]
        k_i = kobayashi.conductivity(psi_i, k_liquid, k_solid)
        A0, A1, A2 = flux[i, 0], flux[i, 1], flux[i, 2]
        diffusion = 0.0
        div_A = 0.0
        heat = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            diffusion += (c_i + eps2[j]) * lap[p] * (psi[j] - psi_i)
            div_A += ((flux[j, 0] - A0) * dNdx[p] + (flux[j, 1] - A1) * dNdy[p]
                      + (flux[j, 2] - A2) * dNdz[p])
            heat += (k_i + kobayashi.conductivity(psi[j], k_liquid, k_solid)) * lap[p] * \
                (T[j] - T_i)
        # the pairs' common 1/2 of (c_i + c_j)/2 and (k_i + k_j)/2 after the sums (exact)
        dpsi = kobayashi.phase_field_increment(0.5 * diffusion, div_A, psi_i, T_i, dt, tau,
                                               alpha, gamma0, T_eq)
        dpsi = _snapped_increment(psi_i, dpsi, bulk_low, bulk_high, bulk_tolerance)
        psi_new[i] = psi_i + dpsi
        T_new[i] = T_i + kobayashi.temperature_increment(0.5 * heat, dpsi, dt, latent_heat)


def step_bounds3d(params: KarmaRappelParams | KobayashiParams,
                  report: StabilityReport) -> StepBounds:
    """The explicit limits of the 3D step from the folded unit Laplacian's spectral bound
    ``rho = 2 / report.dt_max`` (the 2D particle stepper's :func:`sphpf.solvers.sph_pfm.step_bounds`
    with the cubic form's rates of the model, :data:`sphpf.solvers.fd3d.DT_LIMITS`:
    :func:`sphpf.models.karma_rappel.explicit_dt_limits_cubic`,
    :func:`sphpf.models.kobayashi.explicit_dt_limits_cubic`): heat ``2 / (rho D + f)``
    (Kobayashi: ``rho k_max``); phase field with the flux terms bounded like a Laplacian of
    coefficient ``W |A| / |grad phi|``, a gradient radius g with ``2 g^2 = rho``."""
    rho = 2.0 / report.dt_max if math.isfinite(report.dt_max) else 0.0
    limits = DT_LIMITS[params.name](params, rho, math.sqrt(0.5 * rho))
    return StepBounds(report.dt_max, report.growing, report.max_real, limits["heat"],
                      limits["phase_field"], min(limits["heat"], limits["phase_field"]),
                      limits["feedback"])


class Stepper3D(GhostedFields):
    """Explicit Euler for (phi, U) of (KR1c)-(KR4), or Kobayashi's (psi, T) of Eqs. 29, 31
    with the cubic Eq. 26, on 3D particles (by ``params.name``); buffers allocated once.
    ``psi`` and ``T`` hold phi and U on the domain particles then the ghosts (the 2D
    :class:`sphpf.solvers.sph_pfm.Stepper`'s names, so probes and the driver read either);
    ``rotation``: the lab-to-crystal matrix, ``signs``: :func:`flux_signs` of the ghosts,
    ``walls``: :func:`wall_bits` of the domain particles."""

    def __init__(self, ops: ParticleOperators, params: KarmaRappelParams | KobayashiParams,
                 phi0: np.ndarray,
                 U0: np.ndarray, dt: float, rotation: np.ndarray, signs: np.ndarray,
                 walls: np.ndarray, bulk_tolerance: float = 0.0):
        if ops.dNdz is None:
            raise ValueError("Stepper3D needs 3D operators (ParticleOperators.dNdz)")
        if not 0.0 <= bulk_tolerance < 0.1:
            raise ConfigError(f"bulk tolerance = {bulk_tolerance!r} is not allowed: a number "
                              "in [0, 0.1) (solver.bulk_tolerance)")
        n, total = ops.n_domain, ops.n_points
        self.ops, self.params, self.dt = ops, params, float(dt)
        self.rotation = np.ascontiguousarray(rotation, dtype=np.float64)
        self.signs = np.ascontiguousarray(signs, dtype=np.float64)
        self.walls = np.ascontiguousarray(walls, dtype=np.uint8)
        self.bulk_tolerance = float(bulk_tolerance)
        self.psi, self.T = np.zeros(total), np.zeros(total)
        self.psi[:n], self.T[:n] = phi0, U0
        self._psi_new, self._T_new = np.zeros(total), np.zeros(total)
        self._W2 = np.zeros(total)
        self._flux = np.zeros((total, 3))
        self.steps = 0
        self.refill()

    def step(self) -> None:
        ops, p, n = self.ops, self.params, self.ops.n_domain
        eps4, W0 = ANISOTROPY[p.name](p)
        coefficients3d(self.psi, n, ops.indptr, ops.indices, ops.dNdx, ops.dNdy, ops.dNdz,
                       self.walls, eps4, W0, self.rotation, self._W2, self._flux)
        self._fill(self._W2)
        fill_ghost_flux(self._flux, n, ops.ghost_indptr, ops.ghost_indices, ops.ghost_weights,
                        self.signs)
        low, high = WELLS[p.name]
        if p.name == "kobayashi":
            advance3d_kobayashi(self.psi, self.T, n, ops.indptr, ops.indices, ops.dNdx,
                                ops.dNdy, ops.dNdz, ops.laplacian, self._W2, self._flux,
                                self.dt, float(p.tau), float(p.alpha), float(p.gamma0),
                                kobayashi.T_EQ, float(p.latent_heat),
                                float(p.conductivity_liquid), float(p.conductivity_solid),
                                low, high, self.bulk_tolerance, self._psi_new, self._T_new)
        else:
            advance3d(self.psi, self.T, n, ops.indptr, ops.indices, ops.dNdx, ops.dNdy,
                      ops.dNdz, ops.laplacian, self._W2, self._flux, self.dt, p.tau0, p.W0,
                      p.coupling, p.diffusivity, low, high, self.bulk_tolerance,
                      self._psi_new, self._T_new)
        self.psi, self._psi_new = self._psi_new, self.psi
        self.T, self._T_new = self._T_new, self.T
        self.refill()
        self.steps += 1

