"""The narrow-band stepper (paper section 3, steps 2-5): psi on the band's lattice nodes,
T on the coarse domain particles everywhere.

One step of the heat equation (``dt_heat``) carries ``substeps`` psi steps (``dt_psi``):

2. ``T_b = sum_d W_bd T_d`` at each active node (Eq. 34; W: cached rows, ghosts folded in,
   each row summing to 1)
4. ``substeps`` explicit Euler steps of Eq. 37 on the active nodes, exactly as
   :mod:`sphpf.solvers.sph_pfm` (the same pointwise functions of
   :mod:`sphpf.models.kobayashi`), with one lattice stencil (``offsets``, ``dNdx``,
   ``dNdy``, ``lap``) shared by every node; eps^2, a, b on the active nodes and their halo
5. ``T_d += dt_heat sum_j (k_i + k_j)/2 L_ij (T_j - T_i) + K sum_b (V_b / V_d) W_bd dpsi_b``:
   the latent heat of the band's psi change, returned through the transposed Eq. 34 rows,
   so that ``sum_d V_d dT_d = K sum_b V_b dpsi_b`` to round-off.

Karma-Rappel (:mod:`sphpf.models.karma_rappel`): the same pass with ``W(n)`` for ``eps``
(``eps_bar = W0``, ``delta = eps4``), then (KR3) at the nodes (:func:`band_advance_kr`:
``tau(n) = tau0 W^2 / W0^2`` from the stored ``W^2``, the reaction ``[phi - lambda U
(1 - phi^2)] (1 - phi^2)``), U by Eq. 34, and (KR4) on the domain particles with a uniform D
and the latent share 1/2: ``sum_d V_d dU_d = 1/2 sum_b V_b dphi_b``. The step's pointwise
pass is picked by the parameters' model name (:data:`BAND_ADVANCE`, as
:data:`sphpf.solvers.sph_pfm.MODEL_ADVANCE`); ``psi``/``T`` hold phi/U. When the domain's
heat bound is the tighter one (fine domain particles: D = 10), the heat takes
``heat_substeps`` substeps per psi step instead, the latent heat deposited in the first.

U on the band (``fine_substeps`` > 0, ``narrow_band.fine_heat``; uniform D only): U lives on
the key grid too (``U_fine``) and (KR4) is stepped on the active nodes with the psi
stencil's Laplacian, ``fine_substeps`` substeps per psi step, each with its share of the psi
step's latent heat at the node itself; the psi step reads U at its own node. The ring of
nodes the active stencils read but do not step takes U from the domain particles by Eq. 34
at each heat step (the band's boundary values), and a node new to the band starts from them.
The domain particles step as without it (the latent heat deposited through the transposed
rows, so their balance holds to round-off) and are not overwritten by the band's U: the
coupling is one-way, coarse to fine. Measured on the reduced steady-tip case (heat particles
at 1.6 W0, band 0.8): reading U back into the particles deep in the band moved V by +0.56 %
against heat particles at the band's spacing and broke the particles' heat balance by
0.2 %; one-way, -0.27 % with the balance exact.

Nodes outside the active set keep their psi (0 or 1 within the band's tolerance); the wall
ghosts that depend on active nodes are refreshed after each psi step (zero flux). psi on
the domain particles (``psi_d``) is read from the key grid by bilinear interpolation where
the conductivity depends on it. The index sets and rows come from
:mod:`sphpf.discretization.band`; the scene's loop rebuilds them when
:meth:`BandStepper.needs_rebuild` says so.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from sphpf.integrators import rkl2_coefficients
from sphpf.models import karma_rappel
from sphpf.models.karma_rappel import KarmaRappelParams
from sphpf.models.kobayashi import KobayashiParams
from sphpf.operators import ParticleOperators
from sphpf.solvers import lattice_heat
from sphpf.solvers.band_kernels import (
    DEPOSIT_CHUNKS,
    any_diffuse,
    band_advance,
    band_advance_kr,
    band_coefficients,
    deposit_latent,
    fill_wall_ghosts,
    fine_heat_advance,
    fine_heat_rkl2_stage,
    first_bad,
    heat_advance,
    heat_advance_uniform,
    interpolate_rows,
    scatter,
)
from sphpf.solvers.band_state import band_state, restore_band_state
from sphpf.solvers.lattice_heat import LatticeStencil
from sphpf.solvers.sph_pfm import WELLS, heat_terms
from sphpf.solvers.sph_pfm_kernels import fill_ghosts


def phase_of(psi: np.ndarray, name: str) -> np.ndarray:
    """psi mapped onto [0, 1] (liquid 0, solid 1): Karma-Rappel's ``(phi + 1) / 2``, the
    field :mod:`sphpf.discretization.band`'s index sets are built on."""
    low, high = WELLS[name]
    return psi if (low, high) == (0.0, 1.0) else (psi - low) / (high - low)


def psi_dt_bound(band_laplacian_dt: float, params: KobayashiParams | KarmaRappelParams) -> float:
    """Eq. 37's (or KR3's) explicit bound on the band: the phase-field formula of
    :func:`sphpf.solvers.sph_pfm.step_bounds` with the band Laplacian's spectral radius."""
    rho = 2.0 / band_laplacian_dt if math.isfinite(band_laplacian_dt) else 0.0
    if isinstance(params, KarmaRappelParams):
        # the cross terms bounded like a Laplacian of W W', as sph_pfm.step_bounds does
        return karma_rappel.explicit_dt_limits(params, rho, math.sqrt(0.5 * rho))["phase_field"]
    rate = rho * (params.eps_max**2 + params.eps_max * params.deps_max) + \
        0.5 * (1.0 + params.alpha)
    return 2.0 * params.tau / rate


def band_bounds(band_laplacian_dt: float, heat_dt: float, params: KobayashiParams,
                safety: float, psi_safety: float | None = None,
                psi_bound=psi_dt_bound) -> tuple[float, float, int]:
    """``(dt_psi, dt_heat, substeps)``: psi at ``psi_safety`` (default ``safety``) of the band
    operator's bound (``psi_bound``: the phase-field formula of :func:`sphpf.solvers.sph_pfm.
    step_bounds` with the band's spectral radius, :func:`psi_dt_bound`), T at ``safety`` of
    the domain's heat bound, the tighter one sub-cycled: ``dt_heat = substeps dt_psi``.
    """
    psi_dt = (safety if psi_safety is None else psi_safety) * \
        psi_bound(band_laplacian_dt, params)
    heat = safety * heat_dt
    substeps = max(1, int(math.floor(heat / psi_dt * (1.0 + 1e-12))))
    if substeps == 1:
        dt = min(psi_dt, heat)
        return dt, dt, 1
    return psi_dt, substeps * psi_dt, substeps


def band_schedule(psi_dt: float, heat_dt: float, feedback_dt: float,
                  safety: float) -> tuple[float, int, int]:
    """``(dt_psi, psi_substeps, heat_substeps)`` with each field at its own bound.

    ``psi_dt``: the band's phase-field bound (:func:`psi_dt_bound`); ``heat_dt``: one heat
    step's bound on the domain particles (``2 / (rho D + f)``, with the latent feedback f);
    ``feedback_dt``: ``2 / f``, the latent coupling's own limit per heat step (T at the band
    nodes is held over the psi substeps, so the feedback acts once per heat step:
    :func:`sphpf.solvers.sph_pfm.step_bounds`). Coarse domain particles: the heat step
    carries ``psi_substeps`` psi steps; fine ones (D = 10 dominates): each psi step
    carries ``heat_substeps`` heat substeps at the heat bound.
    """
    psi_dt, heat_dt = safety * psi_dt, safety * heat_dt
    if heat_dt >= psi_dt:
        span = min(heat_dt, safety * feedback_dt)
        return psi_dt, max(1, int(math.floor(span / psi_dt * (1.0 + 1e-12)))), 1
    # a whole number of heat steps per psi step, the psi step shortened to fit: the heat
    # sweeps over every domain particle are the dear ones (psi at 0.0685 over heat at
    # 0.062 takes one sweep a step at 0.062, not two at 0.0685)
    substeps = max(1, int(math.floor(psi_dt / heat_dt * (1.0 + 1e-12))))
    return substeps * heat_dt, 1, substeps


class BandStepper:
    """psi on the key grid's active nodes, T on the domain particles (module docstring).

    ``psi`` is the whole key grid (flat), ``theta0`` per node (radians), ``stencil`` one of
    :class:`sphpf.discretization.band_stencil.Stencil`'s fields as arrays (offsets, dNdx, dNdy,
    laplacian), ``band_volume`` each node's area inside the domain (spacing^2 away from the
walls; the wall nodes' half or quarter cells count as such, as the domain particles' volumes
do, or the latent heat of a wall node would be counted twice). ``params`` picks the model
    (:data:`BAND_ADVANCE`); ``heat_substeps`` heat substeps per heat step (:func:`band_schedule`);
    ``heat_stencil`` (optional, a uniform conductivity only) the domain particles' Laplacian
    as one lattice stencil (:func:`sphpf.solvers.lattice_heat.lattice_stencil`).
    """

    def __init__(self, ops: ParticleOperators, params: KobayashiParams | KarmaRappelParams,
                 psi: np.ndarray, theta0: np.ndarray, T0: np.ndarray, volume: np.ndarray,
                 stencil, band_volume: np.ndarray, dt_psi: float, substeps: int,
                 psi_to_domain: sp.csr_matrix, tol: float, heat_substeps: int = 1,
                 heat_stencil: LatticeStencil | None = None, fine_substeps: int = 0,
                 fine_rkl2: int = 0):
        self.ops, self.params = ops, params
        self.psi = np.ascontiguousarray(psi, dtype=np.float64)
        self.offsets = np.ascontiguousarray(stencil.offsets)
        self.dNdx, self.dNdy = stencil.dNdx, stencil.dNdy
        self.lap = stencil.laplacian
        self.dt_psi, self.substeps = float(dt_psi), int(substeps)
        self.heat_substeps = int(heat_substeps)
        self.dt = self.dt_psi * self.substeps  # the heat step, one call of step()
        self.band_volume = np.ascontiguousarray(band_volume, dtype=np.float64)
        self.inverse_volume = 1.0 / np.asarray(volume, dtype=np.float64)
        self.psi_to_domain = psi_to_domain
        self.tol = float(tol)
        # the rebuild predicate's diffuse range: tol of the wells' distance from each well
        low, high = WELLS[params.name]
        self.diffuse = (low + self.tol * (high - low), high - self.tol * (high - low))
        self.latent, self.k_liquid, self.k_solid = heat_terms(params)
        n, total = ops.n_domain, ops.n_points
        self.T = np.zeros(total)
        self.T[:n] = T0
        self._T_new = np.zeros(total)
        self._deposit = np.zeros((DEPOSIT_CHUNKS, n))  # deposit_latent's per-chunk sums
        self.psi_d = np.zeros(total)
        # eps^2 (KR: W^2), a, b per key-grid node, interleaved (band_coefficients), and
        # (cos, sin)(mode theta0) per node for Eq. 26 by complex powers
        self._coef = np.zeros((len(self.psi), 3))
        angle = params.mode * np.asarray(theta0, dtype=np.float64)
        self._rotation = np.column_stack([np.cos(angle), np.sin(angle)])
        self.constant_k = self.k_liquid == self.k_solid
        # the heat sweep streams every domain pair: int32 indices halve their bytes
        self._indices = ops.indices.astype(np.int32 if ops.n_points < 2**31 else np.int64)
        # lattice domain particles with a uniform D: the sweep as one stencil on a grid
        self.heat_stencil = heat_stencil if self.constant_k else None
        if self.heat_stencil is not None:
            self._grid = np.zeros(self.heat_stencil.size)
        self.latent_released = 0.0  # K sum_b V_b dpsi_b so far (the balance's left side)
        # U on the band (narrow_band.fine_heat): U on the whole key grid, stepped on the
        # active nodes with fine_substeps heat substeps per psi step
        self.fine_substeps = int(fine_substeps)
        self.U_fine = np.zeros(len(self.psi)) if self.fine_substeps else None
        # RKL2 stages in place of the substeps (0: substeps; narrow_band.fine_heat_rkl2)
        self.fine_rkl2 = int(fine_rkl2)
        self._rkl2_rows = rkl2_coefficients(self.fine_rkl2) if self.fine_rkl2 else None
        self.steps = 0
        self._fill(self.T)
        self.update_domain_psi()

    def _fill(self, field):
        ops = self.ops
        fill_ghosts(field, ops.n_domain, ops.ghost_indptr, ops.ghost_indices, ops.ghost_weights)

    def update_domain_psi(self) -> np.ndarray:
        """psi on the domain particles from the key grid (bilinear), ghosts filled."""
        n = self.ops.n_domain
        self.psi_d[:n] = self.psi_to_domain @ self.psi
        self._fill(self.psi_d)
        return self.psi_d[:n]

    def fill_walls(self, ghosts: np.ndarray, matrix: sp.csr_matrix) -> None:
        """Wall ghosts' psi from their mirror points (``psi[ghosts] = matrix @ psi``)."""
        fill_wall_ghosts(self.psi, np.ascontiguousarray(ghosts, dtype=np.int64),
                         matrix.indptr.astype(np.int64), matrix.indices.astype(np.int64),
                         matrix.data.astype(np.float64))

    def set_band(self, active, coefficient, watch, rows, ghosts, fine=None) -> None:
        """A new band: its index sets, the Eq. 34 rows (a ``band_rows.TransferRows`` cache)
        and the wall ghosts that depend on its active nodes (``(ids, matrix)``, refreshed
        each psi step);
        with U on the band, its :class:`sphpf.discretization.band.FineHeatSets` ``fine``."""
        if (rows.row_of[active] < 0).any():  # row -1 would read the padding: T_band = 0
            raise ValueError("an active band node has no Eq. 34 row (build its rows first)")
        if (fine is None) != (self.U_fine is None):
            raise ValueError("U on the band needs its fine-heat sets, and only it takes them")
        if fine is not None:
            if (rows.row_of[fine.ring] < 0).any():
                raise ValueError("a ring node of U on the band has no Eq. 34 row")
            self.ring = np.ascontiguousarray(fine.ring, dtype=np.int64)
            self._U_ring = np.zeros(len(self.ring))
            matrix = fine.ghost_matrix
            self.fine_ghosts = (np.ascontiguousarray(fine.ghost_ids, dtype=np.int64),
                                matrix.indptr.astype(np.int64), matrix.indices.astype(np.int64),
                                matrix.data.astype(np.float64))
        ids, matrix = ghosts
        self.ghosts = np.ascontiguousarray(ids, dtype=np.int64)
        self.ghost_indptr = matrix.indptr.astype(np.int64)
        self.ghost_indices = matrix.indices.astype(np.int64)
        self.ghost_weights = matrix.data.astype(np.float64)
        self.active = np.ascontiguousarray(active, dtype=np.int64)
        self.coefficient = np.ascontiguousarray(coefficient, dtype=np.int64)
        self.watch = np.ascontiguousarray(watch, dtype=np.int64)
        self.row_of, self.row_index, self.row_weight = rows.row_of, rows.index, rows.weight
        self.T_band = np.zeros(len(self.active))
        self._psi_out = np.zeros(len(self.active))
        self.dpsi = np.zeros(len(self.active))
        self._dpsi_before = np.zeros(len(self.active))
        self._dpsi_step = np.zeros(len(self.active))
        self._U_out = np.zeros(len(self.active))

    def seed_fine(self, nodes: np.ndarray) -> None:
        """U on the band at ``nodes`` (new to it) from the domain particles (Eq. 34)."""
        values = np.empty(len(nodes))
        interpolate_rows(self.T, np.ascontiguousarray(nodes, dtype=np.int64), self.row_of,
                         self.row_index, self.row_weight, values)
        self.U_fine[nodes] = values

    def step(self) -> None:
        fine = self.U_fine is not None
        if fine:  # the ring from the domain particles; the active nodes keep their own U
            interpolate_rows(self.T, self.ring, self.row_of, self.row_index, self.row_weight,
                             self._U_ring)
            scatter(self._U_ring, self.ring, self.U_fine)
            fill_wall_ghosts(self.U_fine, *self.fine_ghosts)
        else:
            interpolate_rows(self.T, self.active, self.row_of, self.row_index,
                             self.row_weight, self.T_band)
        self.dpsi[:] = 0.0
        for _ in range(self.substeps):
            if fine:
                np.take(self.U_fine, self.active, out=self.T_band)
                self._dpsi_before[:] = self.dpsi
            self.advance_psi()
            scatter(self._psi_out, self.active, self.psi)
            fill_wall_ghosts(self.psi, self.ghosts, self.ghost_indptr, self.ghost_indices,
                             self.ghost_weights)
            if fine:  # this psi step's change, the latent heat's source
                np.subtract(self.dpsi, self._dpsi_before, out=self._dpsi_step)
                self._step_fine_heat(self._dpsi_step)
        if not self.constant_k:
            self.update_domain_psi()
        dt_heat = self.dt / self.heat_substeps
        for substep in range(self.heat_substeps):
            BAND_HEAT[self.params.name](self, dt_heat)
            if substep == 0:  # the step's whole latent heat, once (Eq. 38 / KR4)
                self.latent_released += self.deposit_latent_heat(self._T_new)
            self.T, self._T_new = self._T_new, self.T
            self._fill(self.T)
        self.steps += 1

    def deposit_latent_heat(self, T: np.ndarray) -> float:
        """The step's latent heat into the domain particles' ``T`` through the transposed
        Eq. 34 rows (conservative); returns ``K sum_b V_b dpsi_b``."""
        return deposit_latent(self.dpsi, self.active, self.row_of, self.row_index,
                              self.row_weight, self.latent, self.band_volume,
                              self.inverse_volume, T, self._deposit)

    def advance_psi(self) -> None:
        """One psi step on the active nodes (the model's, :data:`BAND_ADVANCE`): into
        ``_psi_out``, its change added to ``dpsi``."""
        BAND_ADVANCE[self.params.name](self)

    def _step_fine_heat(self, dpsi) -> None:
        """(KR4) on the active nodes over one psi step: ``fine_substeps`` explicit substeps,
        each with its share of the step's latent heat ``latent dpsi``; or, with
        ``fine_rkl2`` stages, one RKL2 step (:meth:`_step_fine_heat_rkl2`)."""
        if self.fine_rkl2:
            self._step_fine_heat_rkl2(dpsi)
            return
        share = self.latent / self.fine_substeps
        dt = self.dt_psi / self.fine_substeps
        for _ in range(self.fine_substeps):
            fine_heat_advance(self.U_fine, self.active, self.offsets, self.lap, dt,
                              self.k_liquid, dpsi, share, self._U_out)
            scatter(self._U_out, self.active, self.U_fine)
            fill_wall_ghosts(self.U_fine, *self.fine_ghosts)

    def _step_fine_heat_rkl2(self, dpsi) -> None:
        """U on the band over one psi step by RKL2 (:func:`sphpf.integrators.
        rkl2_coefficients`): ``fine_rkl2`` stages where ``fine_substeps`` Euler substeps
        would be needed, each one fused pass (:func:`fine_heat_rkl2_stage`). The latent
        source is constant over the step, so the stages carry exactly ``latent dpsi`` in all
        (the scheme is exact on u' = constant)."""
        active, ghosts = self.active, self.fine_ghosts
        start = self.U_fine[active]
        fine_heat_advance(self.U_fine, active, self.offsets, self.lap, self.dt_psi,
                          self.k_liquid, dpsi, self.latent, self._U_out)
        increment0 = self._U_out - start  # dt M(Y_0)
        rows = self._rkl2_rows
        previous, current = start, start + rows[0][2] * increment0
        for mu, nu, mu_tilde, gamma_tilde in rows[1:]:
            scatter(current, active, self.U_fine)
            fill_wall_ghosts(self.U_fine, *ghosts)
            following = np.empty_like(current)
            fine_heat_rkl2_stage(self.U_fine, active, self.offsets, self.lap, self.dt_psi,
                                 self.k_liquid, dpsi, self.latent, current, previous, start,
                                 increment0, mu, nu, mu_tilde, gamma_tilde, following)
            previous, current = current, following
        scatter(current, active, self.U_fine)
        fill_wall_ghosts(self.U_fine, *ghosts)

    def refill(self) -> None:
        """Every value that follows from psi, T and U (after the state was set from outside:
        an integrator's blend of two states): T's ghosts, psi's and U's wall ghosts of the
        band, psi on the domain particles."""
        self._fill(self.T)
        fill_wall_ghosts(self.psi, self.ghosts, self.ghost_indptr, self.ghost_indices,
                         self.ghost_weights)
        if self.U_fine is not None:
            fill_wall_ghosts(self.U_fine, *self.fine_ghosts)
        self.update_domain_psi()

    def state(self) -> dict[str, np.ndarray]:
        """What a checkpoint needs of the stepper to continue bit for bit: psi on the whole
        key grid (nodes outside the band keep their values; wall ghosts included), T with
        its ghosts, the step count, the time steps and the latent heat released so far.
        The index sets and Eq. 34 rows are the scene's (:meth:`set_band`); ``psi_d`` is a
        function of psi where it matters (:meth:`restore`); the rest is per-step scratch."""
        return band_state(self)

    def restore(self, state: dict[str, np.ndarray]) -> None:
        """Continue from :meth:`state` (of a stepper on the same lattice and particles)."""
        restore_band_state(self, state)
        # psi_d enters the step only through the conductivity: refreshed from psi after
        # every step when it varies, irrelevant when it is constant (k_l + 0 psi = k_l)
        self.update_domain_psi()

    def needs_rebuild(self) -> bool:
        return bool(any_diffuse(self.psi, self.watch, *self.diffuse))

    def first_bad(self, psi_range) -> int:
        """A band node with psi outside ``psi_range`` (its id), ``-2 - i`` for a domain
        particle i with a non-finite T, -1 if none."""
        return int(first_bad(self.psi, self.active, self.T, self.ops.n_domain, *psi_range))


def _advance_kobayashi(stepper: BandStepper) -> None:
    """Eq. 37's coefficients on the coefficient set, then one psi step on the active set."""
    s, p = stepper, stepper.params
    band_coefficients(s.psi, s.coefficient, s.offsets, s.dNdx, s.dNdy, p.eps_bar, p.delta,
                      int(p.mode), s._rotation, s._coef)
    band_advance(s.psi, s.T_band, s.active, s.offsets, s.dNdx, s.dNdy, s.lap, s._coef,
                 s.dt_psi, p.tau, p.alpha, p.gamma0, s._psi_out, s.dpsi)


def _advance_karma_rappel(stepper: BandStepper) -> None:
    """The same coefficient pass with ``W0``, ``eps4`` (KR1), then (KR3) on the active set."""
    s, p = stepper, stepper.params
    band_coefficients(s.psi, s.coefficient, s.offsets, s.dNdx, s.dNdy, p.W0, p.eps4,
                      int(p.mode), s._rotation, s._coef)
    band_advance_kr(s.psi, s.T_band, s.active, s.offsets, s.dNdx, s.dNdy, s.lap, s._coef,
                    s.dt_psi, p.tau0, p.W0, p.coupling, s._psi_out, s.dpsi)


def _heat_kobayashi(stepper: BandStepper, dt: float) -> None:
    """Eq. 38's diffusion with Eq. 32's conductivity from psi on the domain particles; one
    conductivity (the default k_l = k_s = 1): without reading psi (the same sums when it is
    1, bit for bit)."""
    s, ops = stepper, stepper.ops
    if s.constant_k:
        heat_advance_uniform(s.T, ops.n_domain, ops.indptr, s._indices, ops.laplacian, dt,
                             s.k_liquid, s._T_new)
        return
    heat_advance(s.T, s.psi_d, ops.n_domain, ops.indptr, s._indices, ops.laplacian, dt,
                 s.k_liquid, s.k_solid, s._T_new)


def _heat_uniform(stepper: BandStepper, dt: float) -> None:
    """(KR4)'s diffusion, one coefficient D: on the grid when the domain particles' operator
    is one lattice stencil (:mod:`sphpf.solvers.lattice_heat`), over the CSR rows if not."""
    s, ops = stepper, stepper.ops
    stencil = s.heat_stencil
    if stencil is not None:
        lattice_heat.advance(stencil, s.T, ops.indptr, s._indices, ops.laplacian, dt,
                             s.k_liquid, s._grid, s._T_new)
        return
    heat_advance_uniform(s.T, ops.n_domain, ops.indptr, s._indices, ops.laplacian, dt,
                         s.k_liquid, s._T_new)


#: One psi step on the band, and one heat step's diffusion on the domain particles, for
#: each model, by its name (``params.name``).
BAND_ADVANCE = {"kobayashi": _advance_kobayashi, "karma_rappel": _advance_karma_rappel}
BAND_HEAT = {"kobayashi": _heat_kobayashi, "karma_rappel": _heat_uniform}
