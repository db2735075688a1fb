"""The 3D narrow-band stepper (issue 30, item 2): phi of Karma and Rappel's model (KR1c, KR3)
on the active nodes of a cubic lattice band (:mod:`sphpf.discretization.band3d`), U on the
coarse domain particles everywhere (KR4) and, with ``fine_substeps`` > 0
(``narrow_band.fine_heat``), on the band's nodes too. The 2D band's step
(:mod:`sphpf.solvers.band`) in the 3D particles' flux form (:mod:`sphpf.solvers.sph_pfm3d`)::

    grad phi_g   = sum_o (phi_{g+o} - phi_g) dN_o                       (Eq. 19, 3 rows)
    W^2_g, A_g   = crystal_flux(grad phi_g)             (KR1c, at the coefficient nodes)
    tau(n_g) dphi/dt = sum_o (W^2_g + W^2_{g+o})/2 L_o (phi_{g+o} - phi_g)
                       + sum_o (A_{g+o} - A_g) . dN_o
                       + phi - phi^3 - lambda U (1 - phi^2)^2             (KR3)

with one lattice stencil ``(offsets, dN, L)`` shared by every node. One step of the domain
heat (``dt``) carries ``substeps`` phi steps (``dt_psi``) or, when the domain's heat bound
is the tighter one, ``heat_substeps`` heat substeps follow one phi step (the latent heat in
the first):

- U at the band: with U on the band, the ring nodes (:func:`sphpf.discretization.band3d.
  ring3`) from the domain particles by the trilinear rows each heat step and the active
  nodes' own U, stepped after each phi step with the band Laplacian (``fine_substeps``
  substeps, each with its share of ``dphi / 2``); without it, U at the active nodes by the
  rows, held over the substeps;
- the domain particles: ``U_d += dt D sum_j L_dj (U_j - U_d) + 1/2 sum_b (V_b / V_d)
  W_bd dphi_b``, the band's latent heat through the transposed rows (one-way coupling: the
  band's U is not read back), so ``sum_d V_d dU_d = 1/2 sum_b V_b dphi_b`` to round-off;
  with :meth:`Band3Stepper.set_feedback` the particles a particle spacing inside the band
  then take the band's U (``narrow_band.fine_heat_feedback``, the heat it moves counted in
  ``feedback_heat``), and with :meth:`Band3Stepper.set_ring_rows` the ring reads its own
  rows (``narrow_band.fine_heat_ring=tricubic``).

Kobayashi's model (psi, T; Eq. 26 cubic in 3D, Eqs. 29, 31) takes the same passes with
``W0 -> eps_bar``, ``eps4 -> delta`` (:data:`sphpf.solvers.sph_pfm3d.ANISOTROPY`), its own
pointwise update (:func:`band_advance3d_kobayashi`: tau constant, Eq. 25's m(T)), the
latent factor K for 1/2 and the one conductivity ``k_l = k_s`` for D
(:data:`HEAT_COEFFICIENT`), as the 3D particles step it.

Walls: phi and U ghosts take their mirror node's value; W^2 is even and the flux A odd in
its wall-normal component across a wall, so a coefficient ghost takes ``(W^2, S A)`` of its
mirror node (``S`` its flux signs, :class:`sphpf.discretization.band3d.Mirrors3`).
The kernels are Numba over the key grid's flat arrays (``cache=True``, float64, one
signature each); the transfer, the latent deposit and the rebuild predicate are the 2D
band's (:mod:`sphpf.solvers.band_kernels`); U's band step is the 2D band's with the nodes of
a run along x innermost (:func:`fine_heat_advance3d`).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from sphpf.models import karma_rappel, kobayashi
from sphpf.models.karma_rappel import KarmaRappelParams
from sphpf.models.kobayashi import KobayashiParams
from sphpf.operators import ParticleOperators
from sphpf.solvers.band_kernels import (
    DEPOSIT_CHUNKS,
    any_diffuse,
    deposit_latent,
    first_bad,
    heat_advance_uniform,
    interpolate_rows,
    scatter,
)
from sphpf.solvers.band_state import band_state, restore_band_state
from sphpf.solvers.half_stencil import half_stencil
from sphpf.solvers.sph_pfm import WELLS, heat_terms
from sphpf.solvers.sph_pfm3d import ANISOTROPY, crystal_flux, wall_tangential
from sphpf.solvers.sph_pfm_kernels import fill_ghosts


def runs_of(nodes: np.ndarray) -> np.ndarray:
    """The runs of consecutive ids in the sorted ``nodes``, as ``starts`` into it (with
    ``len(nodes)`` last): run ``r`` is ``nodes[starts[r]:starts[r + 1]]``, the nodes
    ``nodes[starts[r]] + 0, 1, ...`` along x. :func:`fine_heat_advance3d` loops over a run's
    nodes innermost, so that each stencil pair reads contiguous memory (SIMD; the same sums
    in the same order per node as a loop over the pairs innermost). The phi kernels gain
    little from it (measured: 12 % on the coefficients, none on the update: five arrays a
    pair and runs of about 15 nodes) and keep a node a loop."""
    nodes = np.asarray(nodes, dtype=np.int64)
    breaks = np.flatnonzero(np.diff(nodes) != 1) + 1
    return np.concatenate([[0], breaks, [len(nodes)]]).astype(np.int64)


@njit(cache=True, parallel=True)
def band_coefficients3d(phi, nodes, offsets, dNdx, dNdy, dNdz, walls, eps4, W0, rotation,
                        coef):
    """``coef[g] = (W^2, A_x, A_y, A_z)`` of (KR1c) at ``nodes`` (inside coefficient nodes),
    from Eq. 19's gradient over the shared stencil's pairs (``offsets`` and the weights of
    :func:`half_stencil`: ``sum_p dN_p (phi_{g+o} - phi_{g-o})``, Eq. 19's sum with its odd
    weights, in half the work), then :func:`sphpf.solvers.sph_pfm3d.crystal_flux` (the
    particles' pointwise piece). On a wall (``walls[g]``, a bit per
    axis) the wall-normal component is 0, as phi's even extension makes it: the stencil
    gives it to round-off only, and at a box corner, where every component vanishes, the
    direction of a round-off gradient would set W(n) anywhere in its range (measured: W^2
    0.98 to 1.18 among the three far corners of the axes, breaking x <-> y <-> z at 1e-6
    in phi)."""
    for k in prange(nodes.shape[0]):
        g = nodes[k]
        gx = 0.0
        gy = 0.0
        gz = 0.0
        for p in range(offsets.shape[0]):  # the pairs g +- o (the half stencil)
            d = phi[g + offsets[p]] - phi[g - offsets[p]]
            gx += d * dNdx[p]
            gy += d * dNdy[p]
            gz += d * dNdz[p]
        gx, gy, gz = wall_tangential(gx, gy, gz, walls[g])
        coef[g, 0], coef[g, 1], coef[g, 2], coef[g, 3] = crystal_flux(gx, gy, gz, rotation,
                                                                      eps4, W0)


@njit(cache=True)
def mirror_coefficients(coef, ghosts, sources, signs):
    """A wall ghost's ``(W^2, S A)`` from its mirror node: W^2 even, A's wall-normal
    components odd (``signs``)."""
    for k in range(ghosts.shape[0]):
        g, s = ghosts[k], sources[k]
        coef[g, 0] = coef[s, 0]
        coef[g, 1] = signs[k, 0] * coef[s, 1]
        coef[g, 2] = signs[k, 1] * coef[s, 2]
        coef[g, 3] = signs[k, 2] * coef[s, 3]


@njit(cache=True)
def copy_mirrors(field, ghosts, sources):
    """``field[ghosts] = field[sources]``: an even field's wall ghosts."""
    for k in range(ghosts.shape[0]):
        field[ghosts[k]] = field[sources[k]]


@njit(cache=True)
def _pair_sums(field, g, offsets, dNdx, dNdy, dNdz, lap, coef):
    """At node ``g``, over the half stencil's pairs g +- o: the diffusion's sum
    ``sum_p lap_p ((c_g + c_{g+o}) (f_{g+o} - f_g) + (c_g + c_{g-o}) (f_{g-o} - f_g))``
    (twice the divergence of ``c grad f``: the caller halves it) and ``div A = sum_p dN_p .
    (A_{g+o} - A_{g-o})``, with ``coef[:, 0]`` the diffusion's coefficient and
    ``coef[:, 1:4]`` the flux A."""
    f_g = field[g]
    c_g = coef[g, 0]
    diffusion = 0.0
    div_A = 0.0
    for p in range(offsets.shape[0]):
        j = g + offsets[p]
        i = g - offsets[p]
        diffusion += lap[p] * ((c_g + coef[j, 0]) * (field[j] - f_g)
                               + (c_g + coef[i, 0]) * (field[i] - f_g))
        div_A += ((coef[j, 1] - coef[i, 1]) * dNdx[p] + (coef[j, 2] - coef[i, 2]) * dNdy[p]
                  + (coef[j, 3] - coef[i, 3]) * dNdz[p])
    return diffusion, div_A


@njit(cache=True, parallel=True)
def band_advance3d(phi, U_band, nodes, offsets, dNdx, dNdy, dNdz, lap, coef, dt, tau0, W0,
                   coupling, phi_out, dphi):
    """One Euler step of (KR3) at the active nodes (module docstring) over the half
    stencil's pairs (as :func:`band_coefficients3d`: ``div A = sum_p dN_p . (A_{g+o} -
    A_{g-o})``, the diffusion's two terms of a pair under their one even weight):
    ``phi_out[k]``, ``dphi[k] +=``; the pointwise update is the particles' and the 2D band's
    (:func:`sphpf.models.karma_rappel.phase_field_increment`)."""
    for k in prange(nodes.shape[0]):
        g = nodes[k]
        phi_g = phi[g]
        c_g = coef[g, 0]
        diffusion, div_A = _pair_sums(phi, g, offsets, dNdx, dNdy, dNdz, lap, coef)
        increment = karma_rappel.phase_field_increment(0.5 * diffusion, div_A, phi_g,
                                                       U_band[k], c_g, dt, tau0, W0, coupling)
        phi_out[k] = phi_g + increment
        dphi[k] += increment


@njit(cache=True, parallel=True)
def band_advance3d_kobayashi(psi, T_band, nodes, offsets, dNdx, dNdy, dNdz, lap, coef, dt, tau,
                             alpha, gamma0, T_eq, psi_out, dpsi):
    """One Euler step of Kobayashi's Eq. 29 in divergence form at the active nodes: the sums
    of :func:`band_advance3d` (``coef`` holds ``eps^2`` and the lab-frame flux of the cubic
    Eq. 26) with Kobayashi's pointwise update
    (:func:`sphpf.models.kobayashi.phase_field_increment`, tau constant, Eq. 25's m(T))."""
    for k in prange(nodes.shape[0]):
        g = nodes[k]
        psi_g = psi[g]
        diffusion, div_A = _pair_sums(psi, g, offsets, dNdx, dNdy, dNdz, lap, coef)
        increment = kobayashi.phase_field_increment(0.5 * diffusion, div_A, psi_g, T_band[k],
                                                    dt, tau, alpha, gamma0, T_eq)
        psi_out[k] = psi_g + increment
        dpsi[k] += increment


#: the heat equation's one coefficient on the 3D band by model: KR4's D, Kobayashi's k
#: (Eq. 32 with k_l = k_s, which the 3D band requires: its domain sweep is uniform)
HEAT_COEFFICIENT = {"karma_rappel": lambda p: p.diffusivity,
                    "kobayashi": lambda p: float(p.conductivity_liquid)}


@njit(cache=True, parallel=True)
def fine_heat_advance3d(U, nodes, runs, offsets, lap, dt, diffusivity, source, share, out):
    """U on the band (KR4) at the active nodes (in the ``runs`` of :func:`runs_of`): the 2D
    band's :func:`sphpf.solvers.band_kernels.fine_heat_advance`, ``out[k] = U_g + dt D lap U
    + share source_k``, over the half stencil's pairs (``offsets``, ``lap``: the even
    Laplacian weights of :func:`half_stencil`) with the run's nodes innermost."""
    for r in prange(runs.shape[0] - 1):
        k0 = runs[r]
        g0 = nodes[k0]
        n = runs[r + 1] - k0
        U_g = U[g0:g0 + n]
        heat = np.zeros(n)
        for p in range(offsets.shape[0]):  # the pairs g +- o (the half stencil)
            U_j = U[g0 + offsets[p]:g0 + offsets[p] + n]
            U_i = U[g0 - offsets[p]:g0 - offsets[p] + n]
            w = lap[p]
            for t in range(n):
                heat[t] += w * ((U_j[t] - U_g[t]) + (U_i[t] - U_g[t]))
        for t in range(n):
            out[k0 + t] = U_g[t] + dt * diffusivity * heat[t] + share * source[k0 + t]


class Band3Stepper:
    """phi on the key grid's active nodes, U on the domain particles (and on the band with
    ``fine_substeps``): module docstring. ``phi`` is the whole key grid (flat), ``stencil``
    a :class:`sphpf.discretization.band_stencil3d.Stencil3`, ``band_volume`` each node's
    cell volume inside the box, ``volume`` the domain particles', ``rotation`` the
    lab-to-crystal matrix; ``psi``/``T`` name phi/U as the other steppers do."""

    def __init__(self, ops: ParticleOperators, params: KarmaRappelParams | KobayashiParams,
                 phi: np.ndarray,
                 U0: np.ndarray, volume: np.ndarray, stencil, band_volume: np.ndarray,
                 rotation: np.ndarray, dt_psi: float, substeps: int, heat_substeps: int,
                 fine_substeps: int, tol: float):
        self.ops, self.params = ops, params
        self.psi = np.ascontiguousarray(phi, dtype=np.float64)
        self.offsets = stencil.offsets
        self.half = half_stencil(stencil)  # the phi kernels' pairs g +- o
        self.dNdx, self.dNdy, self.dNdz = stencil.dNdx, stencil.dNdy, stencil.dNdz
        self.lap = stencil.laplacian
        self.rotation = np.ascontiguousarray(rotation, dtype=np.float64)
        self.dt_psi, self.substeps = float(dt_psi), int(substeps)
        self.heat_substeps, self.fine_substeps = int(heat_substeps), int(fine_substeps)
        self.dt = self.dt_psi * self.substeps  # one call of step()
        self.band_volume = np.ascontiguousarray(band_volume, dtype=np.float64)
        self.inverse_volume = 1.0 / np.asarray(volume, dtype=np.float64)
        low, high = WELLS[params.name]
        self.diffuse = (low + tol * (high - low), high - tol * (high - low))
        self.latent = heat_terms(params)[0]  # 1/2 (KR4), K (Eq. 31)
        self.diffusivity = HEAT_COEFFICIENT[params.name](params)
        self.anisotropy = ANISOTROPY[params.name](params)  # (eps4, W0) of crystal_flux
        n, total = ops.n_domain, ops.n_points
        self.T = np.zeros(total)
        self.T[:n] = U0
        self._T_new = np.zeros(total)
        self._deposit = np.zeros((DEPOSIT_CHUNKS, n))
        self._coef = np.zeros((len(self.psi), 4))  # W^2, A per node: one cache line a read
        self._indices = ops.indices.astype(np.int32 if total < 2**31 else np.int64)
        self.U_fine = np.zeros(len(self.psi)) if self.fine_substeps else None
        self.latent_released = 0.0  # 1/2 sum_b V_b dphi_b so far (the balance's left side)
        self.feedback_particles = np.zeros(0, dtype=np.int64)  # U read back from the band
        self.feedback_nodes = np.zeros(0, dtype=np.int64)
        self.feedback_heat = 0.0  # sum_d V_d (U_band - U_d) injected so far
        self.steps = 0
        self._fill(self.T)

    def _fill(self, field) -> None:
        ops = self.ops
        fill_ghosts(field, ops.n_domain, ops.ghost_indptr, ops.ghost_indices, ops.ghost_weights)

    def set_band(self, sets, lattice, rows, mirrors, ring) -> None:
        """A new band: its index sets (the inside coefficient nodes computed, the ghosts
        among them mirrored), the row cache, the wall mirrors, U's ring (None without U on
        the band)."""
        if (rows.row_of[sets.active] < 0).any():
            raise ValueError("an active band node has no transfer row (build its rows first)")
        self.active = np.ascontiguousarray(sets.active, dtype=np.int64)
        self.coefficient = np.ascontiguousarray(
            sets.coefficient[lattice.inside[sets.coefficient]], dtype=np.int64)
        self.active_runs = runs_of(self.active)
        self.watch = np.ascontiguousarray(sets.watch, dtype=np.int64)
        self.walls = lattice.walls
        self.mirrors = mirrors
        self.row_of, self.row_index, self.row_weight = rows.row_of, rows.index, rows.weight
        self._ring_rows = (self.row_of, self.row_index, self.row_weight)
        if (ring is None) != (self.U_fine is None):
            raise ValueError("U on the band needs its ring, and only it takes one")
        if ring is not None:
            if (rows.row_of[ring] < 0).any():
                raise ValueError("a ring node of U on the band has no transfer row")
            self.ring = np.ascontiguousarray(ring, dtype=np.int64)
            self._U_ring = np.zeros(len(ring))
        count = len(self.active)
        self.T_band = np.zeros(count)
        self._psi_out = np.zeros(count)
        self.dpsi = np.zeros(count)
        self._dpsi_before = np.zeros(count)
        self._dpsi_step = np.zeros(count)
        self._U_out = np.zeros(count)

    def set_ring_rows(self, rows) -> None:
        """The ring's own rows (a :class:`sphpf.discretization.band_rows.TransferRows`, e.g.
        :func:`sphpf.discretization.band3d.tricubic_rows`) for U from the domain particles;
        the latent heat and the new nodes' U keep the band's (trilinear) rows."""
        if (rows.row_of[self.ring] < 0).any():
            raise ValueError("a ring node of U on the band has no ring row")
        self._ring_rows = (rows.row_of, rows.index, rows.weight)

    def set_feedback(self, particles: np.ndarray, nodes: np.ndarray,
                     weights: np.ndarray) -> None:
        """The domain particles (``particles``) that take U from the band after each heat
        step (``narrow_band.fine_heat_feedback``): ``U_d = sum_k weights[d, k]
        U_band[nodes[d, k]]`` (active nodes; :func:`sphpf.discretization.band3d.
        feedback_rows3`)."""
        if self.U_fine is None and len(particles):
            raise ValueError("U read back from the band needs U on the band")
        self.feedback_particles = np.ascontiguousarray(particles, dtype=np.int64)
        self.feedback_nodes = np.ascontiguousarray(nodes, dtype=np.int64)
        self.feedback_weights = np.ascontiguousarray(weights, dtype=np.float64)
        self._volume_fed = 1.0 / self.inverse_volume[self.feedback_particles]

    def seed_fine(self, nodes: np.ndarray) -> None:
        """U on the band at ``nodes`` (new to it) from the domain particles."""
        values = np.empty(len(nodes))
        interpolate_rows(self.T, np.ascontiguousarray(nodes, dtype=np.int64), self.row_of,
                         self.row_index, self.row_weight, values)
        self.U_fine[nodes] = values

    def _mirror_fine(self) -> None:
        copy_mirrors(self.U_fine, self.mirrors.coefficient_ghosts,
                     self.mirrors.coefficient_sources)

    def step(self) -> None:
        fine = self.U_fine is not None
        if fine:  # the ring from the domain particles; the active nodes keep their own U
            row_of, index, weight = self._ring_rows
            interpolate_rows(self.T, self.ring, row_of, index, weight, self._U_ring)
            scatter(self._U_ring, self.ring, self.U_fine)
            self._mirror_fine()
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
            copy_mirrors(self.psi, self.mirrors.phi_ghosts, self.mirrors.phi_sources)
            if fine:  # this phi step's change, the latent heat's source
                np.subtract(self.dpsi, self._dpsi_before, out=self._dpsi_step)
                self._step_fine_heat(self._dpsi_step)
        ops = self.ops
        dt_heat = self.dt / self.heat_substeps
        for substep in range(self.heat_substeps):
            heat_advance_uniform(self.T, ops.n_domain, ops.indptr, self._indices,
                                 ops.laplacian, dt_heat, self.diffusivity, self._T_new)
            if substep == 0:  # the step's whole latent heat, once (KR4)
                self.latent_released += deposit_latent(
                    self.dpsi, self.active, self.row_of, self.row_index, self.row_weight,
                    self.latent, self.band_volume, self.inverse_volume, self._T_new,
                    self._deposit)
            self.T, self._T_new = self._T_new, self.T
            self._fill(self.T)
        if len(self.feedback_particles):  # the band's U back into the particles it covers
            fine_U = np.einsum("dk,dk->d", self.U_fine[self.feedback_nodes],
                               self.feedback_weights)
            self.feedback_heat += float(self._volume_fed @
                                        (fine_U - self.T[self.feedback_particles]))
            self.T[self.feedback_particles] = fine_U
            self._fill(self.T)
        self.steps += 1

    def advance_psi(self) -> None:
        """(KR1c)'s coefficients on the coefficient nodes (the ghosts mirrored), then one
        (KR3) step on the active nodes into ``_psi_out``, its change added to ``dpsi``."""
        p, m = self.params, self.mirrors
        h = self.half
        eps4, W0 = self.anisotropy
        band_coefficients3d(self.psi, self.coefficient, h.offsets, h.dNdx, h.dNdy, h.dNdz,
                            self.walls, eps4, W0, self.rotation, self._coef)
        mirror_coefficients(self._coef, m.coefficient_ghosts, m.coefficient_sources,
                            m.coefficient_signs)
        if p.name == "kobayashi":
            band_advance3d_kobayashi(self.psi, self.T_band, self.active, h.offsets, h.dNdx,
                                     h.dNdy, h.dNdz, h.laplacian, self._coef, self.dt_psi,
                                     float(p.tau), float(p.alpha), float(p.gamma0),
                                     kobayashi.T_EQ, self._psi_out, self.dpsi)
        else:
            band_advance3d(self.psi, self.T_band, self.active, h.offsets, h.dNdx, h.dNdy,
                           h.dNdz, h.laplacian, self._coef, self.dt_psi, p.tau0, p.W0,
                           p.coupling, self._psi_out, self.dpsi)

    def _step_fine_heat(self, dpsi) -> None:
        """(KR4) on the active nodes over one phi step: ``fine_substeps`` explicit substeps,
        each with its share of the step's latent heat (the 2D band's kernel)."""
        share = self.latent / self.fine_substeps
        dt = self.dt_psi / self.fine_substeps
        for _ in range(self.fine_substeps):
            fine_heat_advance3d(self.U_fine, self.active, self.active_runs, self.half.offsets,
                                self.half.laplacian, dt, self.diffusivity, dpsi, share,
                                self._U_out)
            scatter(self._U_out, self.active, self.U_fine)
            self._mirror_fine()

    def refill(self) -> None:
        """Every value that follows from phi, U (the ghosts), after a restore."""
        self._fill(self.T)

    def state(self) -> dict[str, np.ndarray]:
        """What a checkpoint needs to continue bit for bit (the index sets and rows are the
        stepper's): the 2D band's (:func:`sphpf.solvers.band_state.band_state`: phi on the whole
        key grid with its wall ghosts, U with its ghosts and on the band, the step count,
        the time steps, the latent heat released) and U's substeps on the band (read back
        by the scene's stepper at a resume)."""
        return {**band_state(self), "fine_substeps": np.array(self.fine_substeps),
                "feedback_heat": np.array(self.feedback_heat)}

    def restore(self, state: dict[str, np.ndarray]) -> None:
        restore_band_state(self, state)
        self.feedback_heat = float(state.get("feedback_heat", 0.0))

    def needs_rebuild(self) -> bool:
        return bool(any_diffuse(self.psi, self.watch, *self.diffuse))

    def first_bad(self, psi_range) -> int:
        """An active node with phi outside ``psi_range`` (its id), ``-2 - i`` for a domain
        particle i with a non-finite U, -1 if none."""
        return int(first_bad(self.psi, self.active, self.T, self.ops.n_domain, *psi_range))
