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
parallel over particles, and allocate nothing per step. With ``substeps`` the heat
equation is sub-cycled inside each phase-field step (its bound is the tighter one).

Karma-Rappel (:mod:`sphpf.models.karma_rappel`, KR3-KR4) shares the gradient and coefficient
pass (``W(n)`` is ``eps`` with ``eps_bar = W0``, ``delta = eps4``; ``coef`` holds ``W^2`` and
``W W' phi_{y,x}``) and the heat substeps (uniform coefficient D, latent share 1/2); only the
fused update differs (:func:`_advance_karma_rappel`: ``tau(n) = tau0 W^2 / W0^2`` from the
stored ``W^2``, (KR3)'s reaction). :class:`Stepper` picks the update by the parameters' model
name (:data:`MODEL_ADVANCE`); ``psi`` and ``T`` hold phi and U.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from sphpf import ConfigError, NumericalError
from sphpf.models import karma_rappel
from sphpf.models.karma_rappel import KarmaRappelParams
from sphpf.models.kobayashi import (
    T_EQ,
    KobayashiParams,
    anisotropy_of_gradient,
    conductivity,
    latent_heat_feedback,
    phase_field_increment,
)
from sphpf.operators import ParticleOperators
from sphpf.solvers.bulk import block_states, blocks_of, neighbours_match
from sphpf.stability import forward_euler_report

PSI_RANGE = (-0.1, 1.1)
#: The admissible range of the phase field of each model (by model name).
PHASE_RANGE = {"kobayashi": PSI_RANGE, "karma_rappel": karma_rappel.PHI_RANGE}
#: The two wells of each model's phase field (liquid, solid), its bulk values: where the phase
#: field and its neighbours hold one of them, the phase-field equation has nothing to do (the
#: band's tolerance ``tol`` is a fraction of their distance, so its sets and rebuild predicate
#: read the same diffuse interface on phi in [-1, 1] as on psi in [0, 1]).
WELLS = {"kobayashi": (0.0, 1.0), "karma_rappel": (-1.0, 1.0)}


@dataclass(frozen=True)
class StepBounds:
    laplacian_dt: float  # forward-Euler bound of the unit Laplacian with ghosts
    growing: bool  # the Laplacian has modes that grow at any dt
    max_real: float
    heat: float  # heat-equation limit (of one heat substep)
    phase_field: float  # Eq. 29 limit
    dt_max: float  # the step's limit without sub-cycling, min(heat, phase_field)
    feedback: float = math.inf  # 2 / f: the latent heat's coupling alone, per phase-field step

    def limit(self, substeps: int = 1) -> float:
        """The phase-field step's limit with ``substeps`` heat substeps inside it."""
        if substeps == 1:
            return self.dt_max
        return min(self.phase_field, self.feedback, substeps * self.heat)

    def substeps_for(self, dt) -> int:
        """The fewest heat substeps that let ``dt`` (``'auto'``: the phase field's own
        limit) hold the heat equation's bound."""
        target = min(self.phase_field, self.feedback) if dt == "auto" else float(dt)
        return max(1, math.ceil(target / self.heat - 1e-9))

    def describe(self) -> str:
        return (f"explicit limits: heat dt < {self.heat:.4g}, phase field dt < "
                f"{self.phase_field:.4g} (from the operator's spectrum)")


def step_bounds(ops: ParticleOperators, params: KobayashiParams | KarmaRappelParams,
                report=None) -> StepBounds:
    """Stable explicit dt from the actual weights (DESIGN note 8).

    ``rho`` is the spectral bound of the folded unit Laplacian (``2 / dt_max`` of its
    forward-Euler report; ``report``: one computed before, e.g. from the discretization
    cache).

    Heat: ``2 / (rho k_max + f)`` with ``f`` the latent heat's feedback on T through the
    driving force (:func:`sphpf.models.kobayashi.latent_heat_feedback`, shared with FD); the
    plain limit ``2 / (rho k_max)`` lets the interface growth go wrong without a blow-up.

    Phase field: the cross terms of Eq. 29 are second derivatives with coefficient
    ``eps eps'``, so they are bounded like a Laplacian of that coefficient:
    ``2 tau / (rho (eps_max^2 + eps_max eps'_max) + (1 + alpha)/2)``. (A Gershgorin bound
    through the first-derivative weights, as for FD, is far too pessimistic for near-flat RBF
    weights, whose absolute row sums are large.)

    Sub-cycled heat (:class:`Stepper` ``substeps``): the feedback acts once per phase-field
    step, ``dT^{n+1}/dT^n = (1 - dt_s rho k)^k - dt f`` for ``k`` substeps of ``dt_s``. With
    each substep under the heat limit above (``1 - dt_s rho k >= -1 + dt_s f``) the product
    stays above ``-(1 - dt f)`` to first order, so the sum stays above -1; the smooth modes
    need ``dt < 2 / f`` (``feedback``).

    Karma-Rappel: :func:`sphpf.models.karma_rappel.explicit_dt_limits` with the same rho
    (heat ``2 / (rho D + f)``, ``f = lambda / (2 tau_min)``; phase field with ``tau_min``).
    """
    if report is None:
        report = forward_euler_report(ops.folded_laplacian())
    rho = 2.0 / report.dt_max if np.isfinite(report.dt_max) else 0.0
    if isinstance(params, KarmaRappelParams):
        # the cross terms bounded like a Laplacian of coefficient W W', as above: a gradient
        # radius g with 2 g^2 = rho turns the model's FD-style bound into that form
        limits = karma_rappel.explicit_dt_limits(params, rho, math.sqrt(0.5 * rho))
        return StepBounds(report.dt_max, report.growing, report.max_real, limits["heat"],
                          limits["phase_field"], min(limits["heat"], limits["phase_field"]),
                          limits["feedback"])
    feedback = latent_heat_feedback(params)
    heat = 2.0 / (rho * params.conductivity_max + feedback)
    rate = (rho * (params.eps_max**2 + params.eps_max * params.deps_max)
            + 0.5 * (1.0 + params.alpha))
    phase_field = 2.0 * params.tau / rate
    return StepBounds(report.dt_max, report.growing, report.max_real, heat, phase_field,
                      min(heat, phase_field), 2.0 / feedback if feedback > 0 else math.inf)


def choose_dt(dt, bounds: StepBounds, safety: float = 0.9, substeps: int = 1) -> float:
    """``dt = 'auto'`` takes ``safety`` x the bound; a number above the bound is refused.

    ``substeps``: heat substeps per phase-field step (:meth:`StepBounds.limit`)."""
    if bounds.growing:
        raise NumericalError(
            f"the Laplacian operator has modes that grow at any dt (max Re(lambda) = "
            f"{bounds.max_real:.3g}): choose another kernel, kernel.h or kernel.laplacian "
            "(uniform random particles: relax them, e.g. particles.relax=10)")
    limit = bounds.limit(substeps)
    if dt == "auto":
        return safety * limit
    if dt >= limit:
        raise ConfigError(f"dt = {dt:g} is not allowed: above the stability bound "
                          f"dt < {limit:.4g} ({bounds.describe()}; {substeps} heat substeps "
                          "per step, solver.heat_substeps); use dt=auto")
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
def _fill_ghost_rows(field, n_domain, ghost_indptr, ghost_indices, ghost_weights):
    """:func:`fill_ghosts` for a row of values per point (each column mapped alike)."""
    for g in prange(ghost_indptr.shape[0] - 1):
        for c in range(field.shape[1]):
            acc = 0.0
            for p in range(ghost_indptr[g], ghost_indptr[g + 1]):
                acc += ghost_weights[p] * field[ghost_indices[p], c]
            field[n_domain + g, c] = acc


@njit(cache=True, inline="always")
def _equal_row(psi, psi_i, start, end, indices):
    """Every neighbour of the row ``start:end`` holds ``psi_i``."""
    for p in range(start, end):
        if psi[indices[p]] != psi_i:
            return False
    return True


@njit(cache=True, inline="always")
def _snap(value, bulk_low, bulk_high, tolerance):
    """``value`` within ``tolerance`` of a bulk value becomes it, so that the bulk stays
    exactly flat (tolerance 0: only equal values, i.e. no change)."""
    if abs(value - bulk_low) <= tolerance:
        return bulk_low
    if abs(value - bulk_high) <= tolerance:
        return bulk_high
    return value


@njit(cache=True, parallel=True)
def _coefficients(psi, n_domain, indptr, indices, dNdx, dNdy, eps_bar, delta, mode, rotation,
                  bulk_low, bulk_high, block_size, block_indptr, block_indices,
                  block_reads_ghost, block_state, coef, level, block_level):
    """``coef[i] = (eps^2, a, b)`` with the anisotropy products a = eps eps' psi_y,
    b = eps eps' psi_x (Eqs. 19, 26-27), interleaved so that the next pass gathers one row.

    ``rotation[i] = (cos, sin)(mode theta0_i)``: several grains each keep their own
    orientation.

    ``level[i] = 1`` where psi_i is a bulk value (``bulk_low``, ``bulk_high``: 0 and 1, or
    phi = -1 and 1) held by every neighbour: there the gradient is exactly zero (the weights
    are not read), so are the products a and b; :func:`_advance` skips Eq. 37's sums on a row
    of such points. Ghost points keep ``level = 0``. A block whose neighbour blocks all hold
    its well (``block_state``, :mod:`sphpf.solvers.bulk`) is level without a look at its
    rows; ``block_level[b] = 1`` where every row of block b is level."""
    for b in prange(block_state.shape[0]):
        level_block = (not block_reads_ghost[b]) and neighbours_match(
            block_state, block_indptr, block_indices, b)
        all_level = True
        for i in range(b * block_size, min(n_domain, (b + 1) * block_size)):
            gx = 0.0
            gy = 0.0
            psi_i = psi[i]
            # the sum below would give exactly +0.0 on a level point
            flat = level_block or ((psi_i == bulk_low or psi_i == bulk_high)
                                   and _equal_row(psi, psi_i, indptr[i], indptr[i + 1],
                                                  indices))
            level[i] = flat
            all_level &= flat
            if not flat:
                for p in range(indptr[i], indptr[i + 1]):
                    d = psi[indices[p]] - psi_i
                    gx += d * dNdx[p]
                    gy += d * dNdy[p]
            eps, deps = anisotropy_of_gradient(gx, gy, eps_bar, delta, mode, rotation[i, 0],
                                               rotation[i, 1])
            coef[i, 0] = eps * eps
            coef[i, 1] = eps * deps * gy
            coef[i, 2] = eps * deps * gx
        block_level[b] = all_level


@njit(cache=True, inline="always")
def _heat_if_flat(level, flat_block, start, end, indices, lap, T, T_i, pair_factor):
    """A row's heat sum ``sum pair_factor L_ij (T_j - T_i)`` and whether the row is flat
    (every point level: Eq. 37 has nothing to do there), for a level row; ``flat_block``:
    known flat (:func:`neighbours_match` on ``block_level``)."""
    heat = 0.0
    flat = True
    for p in range(start, end):
        j = indices[p]
        heat += pair_factor * lap[p] * (T[j] - T_i)
        if not flat_block and level[j] == 0:
            flat = False
    return heat, flat


@njit(cache=True, parallel=True)
def _advance(psi, T, n_domain, indptr, indices, dNdx, dNdy, lap, coef, dt, dt_heat, tau,
             alpha, gamma0, latent_heat, k_liquid, k_solid, level, block_size, block_indptr,
             block_indices, block_reads_ghost, block_level, bulk_low, bulk_high,
             bulk_tolerance, psi_new, T_new, dpsi):
    """Eq. 37 for psi over ``dt`` and, fused in the same pass over the pairs, the first heat
    substep of Eq. 38 over ``dt_heat`` with the latent source ``latent_heat dpsi``.

    A row whose point and neighbours are all ``level`` (:func:`_coefficients`) has Eq. 37's
    right-hand side exactly zero (no differences, no products, and the reaction vanishes at
    psi = 0 or 1): it takes the heat step only, bit for bit the fused loop's ("model only
    what a scene needs", issue 10); a block whose neighbour blocks are all level has only
    such rows. A new psi within ``bulk_tolerance`` of a bulk value is set to it
    (:func:`_snap`), its latent heat that of the change made."""
    for b in prange(block_level.shape[0]):
        flat_block = (not block_reads_ghost[b]) and neighbours_match(
            block_level, block_indptr, block_indices, b)
        for i in range(b * block_size, min(n_domain, (b + 1) * block_size)):
            psi_i = psi[i]
            T_i = T[i]
            c_i = coef[i, 0]
            a_i = coef[i, 1]
            b_i = coef[i, 2]
            k_i = conductivity(psi_i, k_liquid, k_solid)
            start, end = indptr[i], indptr[i + 1]
            # the pair terms' common 1/2 of Eq. 37's (c_i + c_j)/2 and Eq. 38's (k_i + k_j)/2
            # is taken after the sums (exact: a power of two); k_j = k_i on a level row
            heat, flat = 0.0, False
            if level[i] != 0:
                heat, flat = _heat_if_flat(level, flat_block, start, end, indices, lap, T,
                                           T_i, k_i + k_i)
            increment = 0.0
            if not flat:
                diffusion = 0.0
                cross = 0.0
                heat = 0.0
                for p in range(start, end):
                    j = indices[p]
                    diffusion += (c_i + coef[j, 0]) * lap[p] * (psi[j] - psi_i)
                    cross += -(coef[j, 1] - a_i) * dNdx[p] + (coef[j, 2] - b_i) * dNdy[p]
                    heat += (k_i + conductivity(psi[j], k_liquid, k_solid)) * lap[p] * \
                        (T[j] - T_i)
                increment = phase_field_increment(0.5 * diffusion, cross, psi_i, T_i, dt, tau,
                                                  alpha, gamma0, T_EQ)
                snapped = _snap(psi_i + increment, bulk_low, bulk_high, bulk_tolerance)
                if snapped != psi_i + increment:  # the latent heat of the change made
                    increment = snapped - psi_i
            heat *= 0.5
            psi_new[i] = psi_i + increment
            dpsi[i] = increment
            T_new[i] = T_i + dt_heat * heat + latent_heat * increment


@njit(cache=True, parallel=True)
def _advance_karma_rappel(phi, U, n_domain, indptr, indices, dNdx, dNdy, lap, coef, dt,
                          dt_heat, tau0, W0, coupling, diffusivity, latent, level, block_size,
                          block_indptr, block_indices, block_reads_ghost, block_level, bulk_low,
                          bulk_high, bulk_tolerance, phi_new, U_new, dphi):
    """(KR3) for phi over ``dt`` and, fused in the same pass, the first heat substep of (KR4)
    over ``dt_heat`` with the latent source ``latent dphi``: the pair sums of
    :func:`_advance` (``coef[:, 0]`` is ``W^2``), a uniform diffusivity D; flat bulk rows
    and the bulk tolerance as there."""
    for b in prange(block_level.shape[0]):
        flat_block = (not block_reads_ghost[b]) and neighbours_match(
            block_level, block_indptr, block_indices, b)
        for i in range(b * block_size, min(n_domain, (b + 1) * block_size)):
            phi_i = phi[i]
            U_i = U[i]
            c_i = coef[i, 0]
            a_i = coef[i, 1]
            b_i = coef[i, 2]
            start, end = indptr[i], indptr[i + 1]
            heat, flat = 0.0, False
            if level[i] != 0:
                heat, flat = _heat_if_flat(level, flat_block, start, end, indices, lap, U,
                                           U_i, 1.0)
            increment = 0.0
            if not flat:
                diffusion = 0.0
                cross = 0.0
                heat = 0.0
                for p in range(start, end):
                    j = indices[p]
                    diffusion += (c_i + coef[j, 0]) * lap[p] * (phi[j] - phi_i)
                    cross += -(coef[j, 1] - a_i) * dNdx[p] + (coef[j, 2] - b_i) * dNdy[p]
                    heat += lap[p] * (U[j] - U_i)
                increment = karma_rappel.phase_field_increment(0.5 * diffusion, cross, phi_i,
                                                               U_i, c_i, dt, tau0, W0, coupling)
                snapped = _snap(phi_i + increment, bulk_low, bulk_high, bulk_tolerance)
                if snapped != phi_i + increment:
                    increment = snapped - phi_i
            phi_new[i] = phi_i + increment
            dphi[i] = increment
            U_new[i] = U_i + dt_heat * diffusivity * heat + latent * increment


@njit(cache=True, parallel=True)
def _heat_substep(T, psi, n_domain, indptr, indices, lap, dt_heat, latent_heat, dpsi,
                  k_liquid, k_solid, T_new):
    """One more heat substep of Eq. 38 (conductivity of Eq. 32 from ``psi``, the step's
    start) with its share ``latent_heat dpsi`` of the latent heat."""
    uniform = k_liquid == k_solid  # Eq. 32 with k_l = k_s: no psi to gather
    for i in prange(n_domain):
        T_i = T[i]
        heat = 0.0
        if uniform:
            for p in range(indptr[i], indptr[i + 1]):
                heat += lap[p] * (T[indices[p]] - T_i)
            heat *= k_liquid
        else:
            k_i = conductivity(psi[i], k_liquid, k_solid)
            for p in range(indptr[i], indptr[i + 1]):
                j = indices[p]
                heat += 0.5 * (k_i + conductivity(psi[j], k_liquid, k_solid)) * lap[p] * \
                    (T[j] - T_i)
        T_new[i] = T_i + dt_heat * heat + latent_heat * dpsi[i]


@njit(cache=True)
def _first_bad(psi, T, n_domain, psi_low, psi_high):
    for i in range(n_domain):
        if not (psi_low <= psi[i] <= psi_high) or not math.isfinite(T[i]):
            return i
    return -1


WEIGHT_DTYPES = {"float64": np.float64, "float32": np.float32}


class Stepper:
    """Explicit Euler for (psi, T) on particles; buffers allocated once.

    ``theta0`` (per domain particle, radians) overrides ``params.theta0``, e.g. for several
    seeds with their own orientation. ``substeps``: the heat equation takes that many
    substeps of ``dt / substeps`` inside each phase-field step, each with ``1 / substeps`` of
    the step's latent heat ``K (psi^{n+1} - psi^n)`` (Eq. 38), so the total latent heat is
    unchanged. ``weights``: the dtype the pair weights are streamed in (sums stay float64).
    ``bulk_tolerance``: a new phase-field value within it of a bulk value
    (:data:`WELLS`) is set to that value, so that the bulk stays exactly flat and its
    particles skip the phase-field sums (0: only values already equal; solver.bulk_tolerance).
    """

    def __init__(self, ops: ParticleOperators, params: KobayashiParams | KarmaRappelParams,
                 psi0: np.ndarray, T0: np.ndarray, dt: float, theta0: np.ndarray | None = None,
                 substeps: int = 1, weights: str = "float64", bulk_tolerance: float = 0.0):
        n, total = ops.n_domain, ops.n_points
        self.ops, self.params, self.dt = ops, params, float(dt)
        self.substeps = int(substeps)
        if self.substeps < 1:
            raise ConfigError(f"heat substeps = {substeps!r} is not allowed: an integer >= 1")
        self.bulk_tolerance = float(bulk_tolerance)
        if not 0.0 <= self.bulk_tolerance < 0.1:
            raise ConfigError(f"bulk tolerance = {bulk_tolerance!r} is not allowed: a number "
                              "in [0, 0.1) (solver.bulk_tolerance)")
        theta0 = np.full(n, params.theta0) if theta0 is None else \
            np.ascontiguousarray(theta0, dtype=np.float64)
        self.theta0 = theta0
        self._rotation = np.column_stack([np.cos(params.mode * theta0),
                                          np.sin(params.mode * theta0)])
        # the pair arrays are read twice a step: int32 indices (points < 2^31) and, on
        # request, float32 weights cut the bytes streamed; indices already int32 (as
        # radius_neighbors gives them) are shared, not copied (issue 10)
        index_type = np.int32 if total < 2**31 else np.int64
        self._indices = ops.indices.astype(index_type, copy=False)
        dtype = WEIGHT_DTYPES[weights]
        self._dNdx, self._dNdy, self._lap = (np.ascontiguousarray(w, dtype=dtype) for w in
                                             (ops.dNdx, ops.dNdy, ops.laplacian))
        self.psi = np.zeros(total)
        self.T = np.zeros(total)
        self.psi[:n] = psi0
        self.T[:n] = T0
        self._psi_new = np.zeros(total)
        self._T_new = np.zeros(total)
        self._dpsi = np.zeros(n)
        self._coef = np.zeros((total, 3))
        self._level = np.zeros(total, dtype=np.uint8)  # ghosts stay 0 (_coefficients)
        self._blocks = blocks_of(n, ops.indptr, self._indices)
        self._block_state = np.zeros(self._blocks.count, dtype=np.int8)
        self._block_level = np.zeros(self._blocks.count, dtype=np.uint8)
        self.steps = 0
        for field in (self.psi, self.T):
            self._fill(field)

    def _fill(self, field):
        ops = self.ops
        fill = _fill_ghost_rows if field.ndim == 2 else fill_ghosts
        fill(field, ops.n_domain, ops.ghost_indptr, ops.ghost_indices, ops.ghost_weights)

    def step(self) -> None:
        ops = self.ops
        n, k = ops.n_domain, self.substeps
        latent, k_liquid, k_solid = heat_terms(self.params)
        dt_heat, latent = self.dt / k, latent / k
        MODEL_ADVANCE[self.params.name](self, dt_heat, latent)
        self.psi, self._psi_new = self._psi_new, self.psi  # _psi_new: psi^n, for Eq. 32
        self.T, self._T_new = self._T_new, self.T
        self._fill(self.psi)
        self._fill(self.T)
        for _ in range(k - 1):
            _heat_substep(self.T, self._psi_new, n, ops.indptr, self._indices, self._lap,
                          dt_heat, latent, self._dpsi, k_liquid, k_solid, self._T_new)
            self.T, self._T_new = self._T_new, self.T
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

    def heat_step(self) -> None:
        """One step of the heat equation alone over ``dt`` (psi frozen, no latent heat): the
        work far from the interface, where only heat is stepped (and ``sphpf.bench``'s
        ``heat`` kind)."""
        ops = self.ops
        _, k_liquid, k_solid = heat_terms(self.params)
        _heat_substep(self.T, self.psi, ops.n_domain, ops.indptr, self._indices, self._lap,
                      self.dt, 0.0, self._dpsi, k_liquid, k_solid, self._T_new)
        self.T, self._T_new = self._T_new, self.T
        self._fill(self.T)

    def first_bad_particle(self) -> int:
        """Index of a particle outside the admissible range (-1 if none)."""
        return int(_first_bad(self.psi, self.T, self.ops.n_domain,
                              *PHASE_RANGE[self.params.name]))


def heat_terms(params) -> tuple[float, float, float]:
    """The heat equation's latent factor and the two coefficients of Eq. 32 for
    :func:`_heat_substep`: Kobayashi's ``(K, k_l, k_s)``; Karma-Rappel's ``(1/2, D, D)``
    (KR4: uniform, so the substep takes its one-coefficient branch)."""
    if isinstance(params, KarmaRappelParams):
        return karma_rappel.LATENT_FACTOR, params.diffusivity, params.diffusivity
    return params.latent_heat, params.conductivity_liquid, params.conductivity_solid


def _advance_kobayashi_step(stepper: Stepper, dt_heat: float, latent: float) -> None:
    """Eq. 37's coefficients and the fused psi / first heat substep pass (Kobayashi)."""
    ops, p, n = stepper.ops, stepper.params, stepper.ops.n_domain
    low, high = WELLS[p.name]
    blocks = stepper._blocks
    block_states(stepper.psi, n, blocks.size, low, high, stepper._block_state)
    _coefficients(stepper.psi, n, ops.indptr, stepper._indices, stepper._dNdx, stepper._dNdy,
                  p.eps_bar, p.delta, int(p.mode), stepper._rotation, low, high, blocks.size,
                  blocks.indptr, blocks.indices, blocks.reads_ghost, stepper._block_state,
                  stepper._coef, stepper._level, stepper._block_level)
    stepper._fill(stepper._coef)
    _advance(stepper.psi, stepper.T, n, ops.indptr, stepper._indices, stepper._dNdx,
             stepper._dNdy, stepper._lap, stepper._coef, stepper.dt, dt_heat, p.tau, p.alpha,
             p.gamma0, latent, p.conductivity_liquid, p.conductivity_solid, stepper._level,
             blocks.size, blocks.indptr, blocks.indices, blocks.reads_ghost,
             stepper._block_level, low, high, stepper.bulk_tolerance, stepper._psi_new,
             stepper._T_new, stepper._dpsi)


def _advance_karma_rappel_step(stepper: Stepper, dt_heat: float, latent: float) -> None:
    """The same coefficient pass with ``W0``, ``eps4`` (KR1), then (KR3)-(KR4)'s update."""
    ops, p, n = stepper.ops, stepper.params, stepper.ops.n_domain
    low, high = WELLS[p.name]
    blocks = stepper._blocks
    block_states(stepper.psi, n, blocks.size, low, high, stepper._block_state)
    _coefficients(stepper.psi, n, ops.indptr, stepper._indices, stepper._dNdx, stepper._dNdy,
                  p.W0, p.eps4, int(p.mode), stepper._rotation, low, high, blocks.size,
                  blocks.indptr, blocks.indices, blocks.reads_ghost, stepper._block_state,
                  stepper._coef, stepper._level, stepper._block_level)
    stepper._fill(stepper._coef)
    _advance_karma_rappel(stepper.psi, stepper.T, n, ops.indptr, stepper._indices,
                          stepper._dNdx, stepper._dNdy, stepper._lap, stepper._coef,
                          stepper.dt, dt_heat, p.tau0, p.W0, p.coupling, p.diffusivity, latent,
                          stepper._level, blocks.size, blocks.indptr, blocks.indices,
                          blocks.reads_ghost, stepper._block_level, low, high,
                          stepper.bulk_tolerance,
                          stepper._psi_new, stepper._T_new, stepper._dpsi)


#: The coefficient pass and fused update of each model, by its name (``params.name``).
MODEL_ADVANCE = {"kobayashi": _advance_kobayashi_step,
                 "karma_rappel": _advance_karma_rappel_step}
