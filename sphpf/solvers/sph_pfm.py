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
Eq. 90, or mirror interpolation), refreshed after every update: psi, T and ``c`` even
across the wall, the anisotropic flux ``(-a, b)`` reflected (its normal component odd, as the
FD grid's odd ghosts of ``a`` across x walls and of ``b`` across y walls;
:func:`flux_reflection`). The kernels
(:mod:`sphpf.solvers.sph_pfm_kernels`) are Numba, parallel over particles, and allocate
nothing per step. With ``substeps`` the heat
equation is sub-cycled inside each phase-field step (its bound is the tighter one).

Karma-Rappel (:mod:`sphpf.models.karma_rappel`, KR3-KR4) shares the gradient and coefficient
pass (``W(n)`` is ``eps`` with ``eps_bar = W0``, ``delta = eps4``; ``coef`` holds ``W^2`` and
``W W' phi_{y,x}``) and the heat substeps (uniform coefficient D, latent share 1/2); only the
fused update differs (:func:`advance_karma_rappel`: ``tau(n) = tau0 W^2 / W0^2`` from the
stored ``W^2``, (KR3)'s reaction). :class:`Stepper` picks the update by the parameters' model
name (:data:`MODEL_ADVANCE`); ``psi`` and ``T`` hold phi and U.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sphpf import ConfigError, NumericalError
from sphpf.models import karma_rappel
from sphpf.models.karma_rappel import KarmaRappelParams
from sphpf.models.kobayashi import KobayashiParams, latent_heat_feedback
from sphpf.operators import ParticleOperators
from sphpf.solvers.bulk import block_states, blocks_of
from sphpf.solvers.sph_pfm_kernels import (
    advance_karma_rappel,
    advance_kobayashi,
    coefficients,
    fill_ghost_coefficients,
    fill_ghosts,
    first_bad,
    heat_substep,
    level_coefficients,
)
from sphpf.stability import RANDOM_WAY_OUT, forward_euler_report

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


def growth_horizon(params: KobayashiParams | KarmaRappelParams,
                   t_end: float | None) -> float | None:
    """The time over which a run to ``t_end`` applies the unit Laplacian: ``t_end`` times the
    largest factor by which the model's equations multiply it (as in :func:`step_bounds`:
    heat ``k_max`` or ``D``; the phase field's ``(eps_max^2 + eps_max eps'_max) / tau``, or
    ``(W_max^2 + W_max W'_max) / tau_min``). A Laplacian mode with ``Re(lambda) = a`` grows
    by at most ``exp(a horizon)`` in the run: the spectrum check's growth screen is sized
    by it (:func:`sphpf.stability.screen_resolution`). None without ``t_end``."""
    if t_end is None:
        return None
    if isinstance(params, KarmaRappelParams):
        rates = (params.diffusivity,
                 (params.W_max**2 + params.W_max * params.dW_max) / params.tau_min)
    else:
        rates = (params.conductivity_max,
                 (params.eps_max**2 + params.eps_max * params.deps_max) / params.tau)
    return float(t_end) * max(rates)


def choose_dt(dt, bounds: StepBounds, safety: float = 0.9, substeps: int = 1) -> float:
    """``dt = 'auto'`` takes ``safety`` x the bound; a number above the bound is refused.

    ``substeps``: heat substeps per phase-field step (:meth:`StepBounds.limit`)."""
    if bounds.growing:
        raise NumericalError(
            f"the Laplacian operator has modes that grow at any dt (max Re(lambda) = "
            f"{bounds.max_real:.3g}): choose another kernel, kernel.h or kernel.laplacian "
            f"({RANDOM_WAY_OUT})")
    limit = bounds.limit(substeps)
    if dt == "auto":
        return safety * limit
    if dt >= limit:
        raise ConfigError(f"dt = {dt:g} is not allowed: above the stability bound "
                          f"dt < {limit:.4g} ({bounds.describe()}; {substeps} heat substeps "
                          "per step, solver.heat_substeps); use dt=auto")
    return float(dt)


#: Domains whose outer walls are the sides of their bounding box (a ghost beyond the box is
#: reflected across the box's sides: :func:`flux_reflection`).
BOX_WALLS = ("square", "square_with_hole")


def flux_reflection(ghosts, domain) -> np.ndarray:
    """``(g, 3)``: each ghost's reflection ``R = [[r0, r1], [r1, r2]]`` of the anisotropic flux
    ``F = (-a, b)`` (:func:`sphpf.solvers.sph_pfm_kernels.fill_ghost_coefficients`).

    Zero flux mirrors psi evenly across the wall; under a mirror the gradient, and with it the
    flux ``eps eps' (-psi_y, psi_x)`` of a symmetric orientation, is reflected:
    ``F(x') = (I - 2 n n^T) F(x)``, so its normal component is odd (across y = 0 with
    theta0 = 0: psi_y odd, eps' odd, so ``a = eps eps' psi_y`` is even and
    ``b = eps eps' psi_x`` odd; across x = 0 the other way round). Per ghost
    (``ghosts``: a :class:`sphpf.boundary.maps.GhostMap`, ``domain`` its domain):

    - beyond a side of the box of a domain in :data:`BOX_WALLS`: ``r0 = -1`` beyond an x side,
      ``r2 = -1`` beyond a y side (both: the point image at a corner, ``-I``), ``r1 = 0``:
      exact for the three ghost maps on the square's walls;
    - a mirror map's corner fill (``layer`` 0, point images): ``-I``;
    - otherwise the reflection across the tangent at the ghost's wall, ``I - 2 n n^T`` with
      its normal ``n``: exact for a straight wall, and on a curved wall the mirror ghosts'
      own approximation (an anisotropic field is no exact mirror image there). An image
      map's point images at a convex corner of a domain not in :data:`BOX_WALLS` take the
      corner's normal (no such domain is built today)."""
    normal = np.asarray(ghosts.normal, dtype=np.float64)
    nx, ny = normal[:, 0], normal[:, 1]
    reflection = np.column_stack([1.0 - 2.0 * nx * nx, -2.0 * nx * ny, 1.0 - 2.0 * ny * ny])
    reflection[np.asarray(ghosts.layer) == 0] = (-1.0, 0.0, -1.0)
    if domain.name in BOX_WALLS:
        lower, upper = np.asarray(domain.bbox[0], float), np.asarray(domain.bbox[1], float)
        tolerance = 1e-9 * float(np.max(upper - lower))
        outside = (ghosts.x < lower - tolerance) | (ghosts.x > upper + tolerance)
        boxed = outside.any(axis=1)
        signs = np.where(outside[boxed], -1.0, 1.0)
        reflection[boxed] = np.column_stack([signs[:, 0], np.zeros(len(signs)), signs[:, 1]])
    return np.ascontiguousarray(reflection)


WEIGHT_DTYPES = {"float64": np.float64, "float32": np.float32}


class GhostedFields:
    """What the 2D and 3D particle steppers share: ``psi`` and ``T`` on the domain particles
    then the ghosts (valued by the ghost map of ``ops``), ``steps`` and ``dt``: the ghosts'
    refill, the checkpoint's state and the blow-up search."""

    def _fill(self, field) -> None:
        ops = self.ops
        fill_ghosts(field, ops.n_domain, ops.ghost_indptr, ops.ghost_indices, ops.ghost_weights)

    def refill(self) -> None:
        """psi's and T's ghost values from their domain particles (after the state was set
        from outside: an integrator's blend of two states)."""
        self._fill(self.psi)
        self._fill(self.T)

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
        return int(first_bad(self.psi, self.T, self.ops.n_domain,
                              *PHASE_RANGE[self.params.name]))


class Stepper(GhostedFields):
    """Explicit Euler for (psi, T) on particles; buffers allocated once.

    ``theta0`` (per domain particle, radians) overrides ``params.theta0``, e.g. for several
    seeds with their own orientation. ``substeps``: the heat equation takes that many
    substeps of ``dt / substeps`` inside each phase-field step, each with ``1 / substeps`` of
    the step's latent heat ``K (psi^{n+1} - psi^n)`` (Eq. 38), so the total latent heat is
    unchanged. ``weights``: the dtype the pair weights are streamed in (sums stay float64).
    ``bulk_tolerance``: a new phase-field value within it of a bulk value
    (:data:`WELLS`) is set to that value, so that the bulk stays exactly flat and its
    particles skip the phase-field sums (0: only values already equal; solver.bulk_tolerance).
    ``reflection``: each ghost's reflection of the anisotropic flux (:func:`flux_reflection`,
    which the driver passes); None leaves the flux even across every wall (right only where
    the wall is far from the interface, or the products a and b vanish near it).
    """

    def __init__(self, ops: ParticleOperators, params: KobayashiParams | KarmaRappelParams,
                 psi0: np.ndarray, T0: np.ndarray, dt: float, theta0: np.ndarray | None = None,
                 substeps: int = 1, weights: str = "float64", bulk_tolerance: float = 0.0,
                 reflection: np.ndarray | None = None):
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
        count = total - n
        if reflection is None:
            reflection = np.tile([1.0, 0.0, 1.0], (count, 1))
        self._reflection = np.ascontiguousarray(reflection, dtype=np.float64)
        if self._reflection.shape != (count, 3):
            raise ValueError(f"reflection has shape {self._reflection.shape}, not the "
                             f"ghosts' ({count}, 3)")
        self._level_coef = None  # the coefficients at a zero gradient (_coefficient_pass)
        self._level = np.zeros(total, dtype=np.uint8)  # ghosts stay 0 (coefficients)
        self._blocks = blocks_of(n, ops.indptr, self._indices)
        self._block_state = np.zeros(self._blocks.count, dtype=np.int8)
        self._block_level = np.zeros(self._blocks.count, dtype=np.uint8)
        self.steps = 0
        for field in (self.psi, self.T):
            self._fill(field)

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
            heat_substep(self.T, self._psi_new, n, ops.indptr, self._indices, self._lap,
                          dt_heat, latent, self._dpsi, k_liquid, k_solid, self._T_new)
            self.T, self._T_new = self._T_new, self.T
            self._fill(self.T)
        self.steps += 1

    def heat_step(self) -> None:
        """One step of the heat equation alone over ``dt`` (psi frozen, no latent heat): the
        work far from the interface, where only heat is stepped (and ``sphpf.bench``'s
        ``heat`` kind)."""
        ops = self.ops
        _, k_liquid, k_solid = heat_terms(self.params)
        heat_substep(self.T, self.psi, ops.n_domain, ops.indptr, self._indices, self._lap,
                      self.dt, 0.0, self._dpsi, k_liquid, k_solid, self._T_new)
        self.T, self._T_new = self._T_new, self.T
        self._fill(self.T)



def heat_terms(params) -> tuple[float, float, float]:
    """The heat equation's latent factor and the two coefficients of Eq. 32 for
    :func:`heat_substep`: Kobayashi's ``(K, k_l, k_s)``; Karma-Rappel's ``(1/2, D, D)``
    (KR4: uniform, so the substep takes its one-coefficient branch)."""
    if isinstance(params, KarmaRappelParams):
        return karma_rappel.LATENT_FACTOR, params.diffusivity, params.diffusivity
    return params.latent_heat, params.conductivity_liquid, params.conductivity_solid


def _coefficient_pass(stepper: Stepper, eps_bar: float, delta: float) -> tuple[float, float]:
    """The blocks' states, Eq. 26's coefficients (with ``eps_bar``, ``delta``: Kobayashi's,
    or KR1's ``W0``, ``eps4``) and their ghost values; returns the model's wells."""
    ops, p, n, blocks = stepper.ops, stepper.params, stepper.ops.n_domain, stepper._blocks
    low, high = WELLS[p.name]
    if stepper._level_coef is None:  # once: the model's constants are the stepper's
        stepper._level_coef = np.empty((n, 3))
        level_coefficients(n, eps_bar, delta, int(p.mode), stepper._rotation,
                           stepper._level_coef)
    block_states(stepper.psi, n, blocks.size, low, high, stepper._block_state)
    coefficients(stepper.psi, n, ops.indptr, stepper._indices, stepper._dNdx, stepper._dNdy,
                 eps_bar, delta, int(p.mode), stepper._rotation, low, high, blocks.size,
                 blocks.indptr, blocks.indices, blocks.reads_ghost, stepper._block_state,
                 stepper._level_coef, stepper._coef, stepper._level, stepper._block_level)
    fill_ghost_coefficients(stepper._coef, n, ops.ghost_indptr, ops.ghost_indices,
                            ops.ghost_weights, stepper._reflection)
    return low, high


def _advance_kobayashi_step(stepper: Stepper, dt_heat: float, latent: float) -> None:
    """Eq. 37's coefficients and the fused psi / first heat substep pass (Kobayashi)."""
    ops, p, n, blocks = stepper.ops, stepper.params, stepper.ops.n_domain, stepper._blocks
    low, high = _coefficient_pass(stepper, p.eps_bar, p.delta)
    advance_kobayashi(stepper.psi, stepper.T, n, ops.indptr, stepper._indices, stepper._dNdx,
                      stepper._dNdy, stepper._lap, stepper._coef, stepper.dt, dt_heat, p.tau,
                      p.alpha, p.gamma0, latent, p.conductivity_liquid, p.conductivity_solid,
                      stepper._level, blocks.size, blocks.indptr, blocks.indices,
                      blocks.reads_ghost, stepper._block_level, low, high,
                      stepper.bulk_tolerance, stepper._psi_new, stepper._T_new, stepper._dpsi)


def _advance_karma_rappel_step(stepper: Stepper, dt_heat: float, latent: float) -> None:
    """The same coefficient pass with ``W0``, ``eps4`` (KR1), then (KR3)-(KR4)'s update."""
    ops, p, n, blocks = stepper.ops, stepper.params, stepper.ops.n_domain, stepper._blocks
    low, high = _coefficient_pass(stepper, p.W0, p.eps4)
    advance_karma_rappel(stepper.psi, stepper.T, n, ops.indptr, stepper._indices,
                         stepper._dNdx, stepper._dNdy, stepper._lap, stepper._coef,
                         stepper.dt, dt_heat, p.tau0, p.W0, p.coupling, p.diffusivity, latent,
                         stepper._level, blocks.size, blocks.indptr, blocks.indices,
                         blocks.reads_ghost, stepper._block_level, low, high,
                         stepper.bulk_tolerance, stepper._psi_new, stepper._T_new,
                         stepper._dpsi)


#: The coefficient pass and fused update of each model, by its name (``params.name``).
MODEL_ADVANCE = {"kobayashi": _advance_kobayashi_step,
                 "karma_rappel": _advance_karma_rappel_step}
