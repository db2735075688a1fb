"""The Gauss band's steps (paper section 3): psi on the active refinement particles (the
mesh's Gauss points, :mod:`sphpf.discretization.gauss_band`), T on the domain particles
everywhere. It is the lattice band's stepper (:class:`sphpf.solvers.band.BandStepper`:
Eq. 34 to the band, the heat sweep, the latent heat back through the transposed rows, the
rebuild predicate, the state) with psi's operator per point instead of one shared lattice
stencil: each point's cached row (neighbour ids, Eq. 19's weights, the Laplacian weights),
read by the Numba kernels below (pure functions over the padded row arrays).

One psi step (Eq. 37, DESIGN notes 2-3): ``coef = (eps^2, a, b)`` on the coefficient set
(the active points and every point their rows read) from each row's gradient; at a ghost its
parent's (as the domain particles' ghost maps copy them); then

    psi_i += dt / tau [ sum_j (c_i + c_j)/2 L_ij (psi_j - psi_i)
                        - sum_j (a_j - a_i) dN_ij/dx + sum_j (b_j - b_i) dN_ij/dy + f(psi, T) ]

on the active points, and the ghosts take their parents' psi (zero flux). Kobayashi's model
only (the Karma-Rappel scenes run the lattice band).

U on the band (``narrow_band.fine_heat``, one conductivity D; the lattice band's, section
"U on the band" of docs/narrow_band.md): T is stepped on the active points too, Eq. 38
``U_i += dt D sum_j L_ij (U_j - U_i) + K dpsi_i`` with each point's own Laplacian row (psi's)
and the latent heat of the psi step at the point itself, ``fine_substeps`` substeps per psi
step; the points the active rows read but do not step (the ring) take T from the domain
particles by Eq. 34 at each heat step, a ghost its parent's U (zero flux). The domain
particles step as without it (one-way coupling, as the lattice band's).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from sphpf.models.kobayashi import T_EQ, phase_field_increment
from sphpf.solvers.band import BandStepper
from sphpf.solvers.band_kernels import fill_wall_ghosts, scatter
from sphpf.solvers.sph_pfm_kernels import _coefficient_row


@njit(cache=True, parallel=True)
def row_coefficients(psi, nodes, row_of, index, length, dNdx, dNdy, eps_bar, delta, mode,
                     rotation, coef):
    """``coef[g] = (eps^2, eps eps' psi_y, eps eps' psi_x)`` at ``nodes`` (Eqs. 19, 26-27),
    each from its own row."""
    for k in prange(nodes.shape[0]):
        g = nodes[k]
        r = row_of[g]
        gx = 0.0
        gy = 0.0
        psi_g = psi[g]
        for m in range(length[r]):
            d = psi[index[r, m]] - psi_g
            gx += d * dNdx[r, m]
            gy += d * dNdy[r, m]
        _coefficient_row(gx, gy, eps_bar, delta, mode, rotation, g, coef)


@njit(cache=True)
def reflect_parent_rows(coef, ghosts, parent, reflection):
    """Each ghost's coefficients from its parent's: ``c = eps^2`` as it is, the anisotropic
    flux ``F = (-a, b)`` reflected across the wall, ``R F`` with ``R = [[r0, r1], [r1, r2]]``
    (``reflection[k]``, :func:`wall_reflection`): zero flux makes psi even across the wall,
    and with it F's normal component odd (as :func:`sphpf.solvers.sph_pfm.flux_reflection`
    for the domain particles' ghosts)."""
    for k in range(ghosts.shape[0]):
        g, p = ghosts[k], parent[k]
        r0, r1, r2 = reflection[k, 0], reflection[k, 1], reflection[k, 2]
        a, b = coef[p, 1], coef[p, 2]
        coef[g, 0] = coef[p, 0]
        coef[g, 1] = r0 * a - r1 * b  # -a_g = r0 (-a) + r1 b
        coef[g, 2] = -r1 * a + r2 * b  # b_g = r1 (-a) + r2 b


def wall_reflection(cloud) -> np.ndarray:
    """``(ghosts, 3)``: ``I - 2 n n^T`` for each ghost, ``n`` the unit vector from its parent
    to it (the ghost is the parent's image across the tangent at the nearest wall point:
    exact on a straight wall, the ghosts' own approximation on a curved one)."""
    offset = cloud.x[cloud.n:] - cloud.x[cloud.ghost_parent]
    length = np.linalg.norm(offset, axis=1, keepdims=True)
    normal = np.divide(offset, length, out=np.zeros_like(offset), where=length > 0)
    nx, ny = normal[:, 0], normal[:, 1]
    return np.ascontiguousarray(np.column_stack([1.0 - 2.0 * nx * nx, -2.0 * nx * ny,
                                                 1.0 - 2.0 * ny * ny]))


@njit(cache=True, parallel=True)
def row_advance(psi, T_band, nodes, row_of, index, length, dNdx, dNdy, lap, coef, dt, tau,
                alpha, gamma0, psi_out, dpsi):
    """One Euler step of Eq. 37 at the active points: ``psi_out[k]``, ``dpsi[k] +=``."""
    for k in prange(nodes.shape[0]):
        g = nodes[k]
        r = row_of[g]
        psi_g = psi[g]
        c_g, a_g, b_g = coef[g, 0], coef[g, 1], coef[g, 2]
        diffusion = 0.0
        cross = 0.0
        for m in range(length[r]):
            j = index[r, m]
            diffusion += 0.5 * (c_g + coef[j, 0]) * lap[r, m] * (psi[j] - psi_g)
            cross += -(coef[j, 1] - a_g) * dNdx[r, m] + (coef[j, 2] - b_g) * dNdy[r, m]
        increment = phase_field_increment(diffusion, cross, psi_g, T_band[k], dt, tau, alpha,
                                          gamma0, T_EQ)
        psi_out[k] = psi_g + increment
        dpsi[k] += increment


@njit(cache=True, parallel=True)
def row_heat_advance(U, nodes, row_of, index, length, lap, dt, diffusivity, source, share,
                     out):
    """U on the band at the active points (Eq. 38, one conductivity ``diffusivity``):
    ``out[k] = U_g + dt D sum_j L_gj (U_j - U_g) + share source_k``, each point's own
    Laplacian row (difference form) and ``source`` the psi change at point k."""
    for k in prange(nodes.shape[0]):
        g = nodes[k]
        r = row_of[g]
        U_g = U[g]
        heat = 0.0
        for m in range(length[r]):
            heat += lap[r, m] * (U[index[r, m]] - U_g)
        out[k] = U_g + dt * diffusivity * heat + share * source[k]


class EmptyStencil:
    """The lattice stencil's fields, empty: the Gauss band's rows are per point."""

    offsets = np.zeros(0, np.int64)
    dNdx = dNdy = laplacian = np.zeros(0)


class GaussBandSolver(BandStepper):
    """psi on the cloud's active points, T on the domain particles (module docstring).

    ``psi`` holds the cloud and its ghosts (``cloud.size``), ``theta0`` per entry; the band
    volumes are ``cloud.volume``, the Gauss weights (the ghosts' are never read: they are
    not stepped).
    """

    def __init__(self, ops, params, psi, theta0, T0, volume, cloud, dt_psi, substeps,
                 psi_to_domain, tol, heat_substeps=1, shared=False, fine_substeps=0):
        super().__init__(ops, params, psi, theta0, T0, volume, EmptyStencil(), cloud.volume,
                         dt_psi, substeps, psi_to_domain, tol, heat_substeps,
                         fine_substeps=fine_substeps)
        self.ghost_parent = np.ascontiguousarray(cloud.ghost_parent, dtype=np.int64)
        self.all_ghosts = cloud.ghost_ids
        self.ghost_reflection = wall_reflection(cloud)
        self.stencil_rows = None
        # narrow_band.coupling=shared: psi on the domain particles at the last step
        self.shared = bool(shared)
        self._shared_psi = psi_to_domain @ self.psi if self.shared else None

    def deposit_latent_heat(self, T: np.ndarray) -> float:
        """``coupling=transfer``: the lattice band's (the transposed Eq. 34 rows). ``shared``
        (the paper's shared domain particles): each domain particle's own Eq. 38 latent term
        ``K (psi_d^{n+1} - psi_d^n)``, psi_d its own band value (``psi_to_domain`` selects
        the vertices of the cloud), which does not conserve the band's ``K sum_b V_b
        dpsi_b`` (returned, as the record of it)."""
        if not self.shared:
            return super().deposit_latent_heat(T)
        now = self.psi_to_domain @ self.psi
        T[:len(now)] += self.latent * (now - self._shared_psi)
        self._shared_psi = now
        return self.latent * float(self.band_volume[self.active] @ self.dpsi)

    def restore(self, state) -> None:
        super().restore(state)
        if self.shared:
            self._shared_psi = self.psi_to_domain @ self.psi

    def refill(self) -> None:
        """The lattice band's, and with ``shared`` the domain particles' psi the next
        step's latent heat starts from: an SSP blend sets psi between two Euler steps, and
        Eq. 38's ``K (psi_d^{n+1} - psi_d^n)`` must count from the blended psi, not from the
        last stage's (that would lose the stage's share of the heat at every step)."""
        super().refill()
        if self.shared:
            self._shared_psi = self.psi_to_domain @ self.psi

    def set_stencil_rows(self, rows) -> None:
        """The cached stencil rows (a ``gauss_band.StencilRows``, possibly grown)."""
        if (rows.row_of[self.coefficient] < 0).any():
            raise ValueError("a coefficient point of the band has no stencil row")
        # the rows' own arrays (their ids int32: both passes stream every active row), not a
        # copy: a rebuild's cost follows the rows it adds, not all the rows built so far
        self.stencil_rows = (rows.row_of, rows.index, rows.length, rows.dNdx, rows.dNdy,
                             rows.lap)

    def _step_fine_heat(self, dpsi) -> None:
        """U on the band over one psi step (module docstring): ``fine_substeps`` explicit
        substeps by the points' own Laplacian rows, each with its share of ``K dpsi``."""
        row_of, index, length, _, _, lap = self.stencil_rows
        share = self.latent / self.fine_substeps
        dt = self.dt_psi / self.fine_substeps
        for _ in range(self.fine_substeps):
            row_heat_advance(self.U_fine, self.active, row_of, index, length, lap, dt,
                             self.k_liquid, dpsi, share, self._U_out)
            scatter(self._U_out, self.active, self.U_fine)
            fill_wall_ghosts(self.U_fine, *self.fine_ghosts)

    def advance_psi(self) -> None:
        """Eq. 37's coefficients on the coefficient set (ghosts: their parents', the flux
        reflected), then one psi step on the active points."""
        p = self.params
        row_of, index, length, dNdx, dNdy, lap = self.stencil_rows
        row_coefficients(self.psi, self.coefficient, row_of, index, length, dNdx, dNdy,
                         p.eps_bar, p.delta, int(p.mode), self._rotation, self._coef)
        reflect_parent_rows(self._coef, self.all_ghosts, self.ghost_parent,
                            self.ghost_reflection)
        row_advance(self.psi, self.T_band, self.active, row_of, index, length, dNdx, dNdy,
                    lap, self._coef, self.dt_psi, p.tau, p.alpha, p.gamma0, self._psi_out,
                    self.dpsi)
