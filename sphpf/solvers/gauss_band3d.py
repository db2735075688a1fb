"""The Gauss band's psi step in 3D (paper section 3 on the tetrahedra of ``particles=mesh``):
the 2D Gauss band's solver (:class:`sphpf.solvers.gauss_band.GaussBandSolver`: Eq. 34 to
the band, the heat sweep over the domain particles, the latent heat back, U on the band,
the state) with Kobayashi's 3D psi step of the 3D particles
(:func:`sphpf.solvers.sph_pfm3d.advance3d_kobayashi`: Eq. 26 cubic, Eq. 29 in divergence
form) on each active point's own row::

    coef_g      = (eps^2, R^T A(R grad psi_g))   on the coefficient set       (Eq. 19, 26)
    psi_g      += dt / tau [ sum_j (c_g + c_j)/2 L_gj (psi_j - psi_g)
                             + sum_j (A_j - A_g) . grad N_gj + f(psi_g, T_g) ]  (Eq. 29)

A ghost (a mirror image across the box's axis-plane walls,
:func:`sphpf.discretization.gauss_cloud.mirror_ghosts`) takes its parent's ``eps^2`` and
its flux with the components along the mirrored axes negated (zero flux: psi even across
the wall, the flux's normal component odd, as the 3D particles' ghosts,
:func:`sphpf.solvers.sph_pfm3d.flux_signs`). A point on a wall (a shared vertex) has its
gradient's wall-normal components set to 0, as the 3D particles' do
(:func:`sphpf.solvers.sph_pfm3d.wall_tangential`). Karma and Rappel's model takes the same
coefficient pass with ``W0``, ``eps4`` (KR1c) and (KR3) for Eq. 29 (:func:`row_advance3d_kr`),
phi and U in psi's and T's places, as the lattice band's.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from sphpf.models import karma_rappel
from sphpf.models.kobayashi import T_EQ, phase_field_increment
from sphpf.solvers.fd3d import crystal_rotation
from sphpf.solvers.gauss_band import GaussBandSolver
from sphpf.solvers.sph_pfm3d import (
    ANISOTROPY,
    crystal_flux,
    flux_signs,
    wall_bits,
    wall_tangential,
)


@njit(cache=True, parallel=True)
def row_coefficients3d(psi, nodes, row_of, index, length, dNdx, dNdy, dNdz, walls, eps4, W0,
                       rotation, coef):
    """``coef[g] = (eps^2, R^T A)`` at ``nodes`` from each one's row (module docstring)."""
    for k in prange(nodes.shape[0]):
        g = nodes[k]
        r = row_of[g]
        psi_g = psi[g]
        gx = 0.0
        gy = 0.0
        gz = 0.0
        for m in range(length[r]):
            d = psi[index[r, m]] - psi_g
            gx += d * dNdx[r, m]
            gy += d * dNdy[r, m]
            gz += d * dNdz[r, m]
        gx, gy, gz = wall_tangential(gx, gy, gz, walls[g])
        coef[g, 0], coef[g, 1], coef[g, 2], coef[g, 3] = crystal_flux(gx, gy, gz, rotation,
                                                                      eps4, W0)


@njit(cache=True)
def mirror_parent_rows(coef, ghosts, parent, signs):
    """Each ghost's coefficients from its parent's: ``eps^2`` as it is, the flux's
    components times ``signs`` (-1 along each mirrored axis)."""
    for k in range(ghosts.shape[0]):
        g, p = ghosts[k], parent[k]
        coef[g, 0] = coef[p, 0]
        for axis in range(3):
            coef[g, 1 + axis] = signs[k, axis] * coef[p, 1 + axis]


@njit(cache=True, inline="always")
def _row_sums(psi, g, r, index, length, dNdx, dNdy, dNdz, lap, coef):
    """Point g's ``sum_j (c_g + c_j) L_gj (psi_j - psi_g)`` and ``sum_j (A_j - A_g) . grad
    N_gj`` over its row r (both models' step)."""
    psi_g = psi[g]
    c_g, A0, A1, A2 = coef[g, 0], coef[g, 1], coef[g, 2], coef[g, 3]
    diffusion = 0.0
    div_A = 0.0
    for m in range(length[r]):
        j = index[r, m]
        diffusion += (c_g + coef[j, 0]) * lap[r, m] * (psi[j] - psi_g)
        div_A += ((coef[j, 1] - A0) * dNdx[r, m] + (coef[j, 2] - A1) * dNdy[r, m]
                  + (coef[j, 3] - A2) * dNdz[r, m])
    return diffusion, div_A


@njit(cache=True, parallel=True)
def row_advance3d(psi, T_band, nodes, row_of, index, length, dNdx, dNdy, dNdz, lap, coef, dt,
                  tau, alpha, gamma0, psi_out, dpsi):
    """One Euler step of Eq. 29 at the active points: ``psi_out[k]``, ``dpsi[k] +=``."""
    for k in prange(nodes.shape[0]):
        g = nodes[k]
        diffusion, div_A = _row_sums(psi, g, row_of[g], index, length, dNdx, dNdy, dNdz, lap,
                                     coef)
        # the pairs' common 1/2 of (c_g + c_j)/2 after the sum, as the 3D particles'
        increment = phase_field_increment(0.5 * diffusion, div_A, psi[g], T_band[k], dt, tau,
                                          alpha, gamma0, T_EQ)
        psi_out[k] = psi[g] + increment
        dpsi[k] += increment


@njit(cache=True, parallel=True)
def row_advance3d_kr(phi, U_band, nodes, row_of, index, length, dNdx, dNdy, dNdz, lap, coef,
                     dt, tau0, W0, coupling, phi_out, dphi):
    """One Euler step of (KR3) at the active points (the 3D particles' :func:`sphpf.solvers.
    sph_pfm3d.advance3d` sums on each point's row): ``phi_out[k]``, ``dphi[k] +=``."""
    for k in prange(nodes.shape[0]):
        g = nodes[k]
        diffusion, div_A = _row_sums(phi, g, row_of[g], index, length, dNdx, dNdy, dNdz, lap,
                                     coef)
        increment = karma_rappel.phase_field_increment(0.5 * diffusion, div_A, phi[g],
                                                       U_band[k], coef[g, 0], dt, tau0, W0,
                                                       coupling)
        phi_out[k] = phi[g] + increment
        dphi[k] += increment


class GaussBand3Solver(GaussBandSolver):
    """The 2D Gauss band's solver with the 3D psi step (module docstring); ``bbox``: the
    domain's box (its walls the mirror planes)."""

    def __init__(self, ops, params, psi, theta0, T0, volume, cloud, dt_psi, substeps,
                 psi_to_domain, tol, bbox, shared=False, fine_substeps=0):
        super().__init__(ops, params, psi, theta0, T0, volume, cloud, dt_psi, substeps,
                         psi_to_domain, tol, shared=shared, fine_substeps=fine_substeps)
        self._coef = np.zeros((cloud.size, 4))  # eps^2 and the lab-frame flux
        self.crystal = crystal_rotation(float(params.theta0))
        self.ghost_signs = np.ascontiguousarray(flux_signs(cloud.x[cloud.n:], bbox))
        self.walls = np.zeros(cloud.size, np.uint8)
        self.walls[:cloud.n] = wall_bits(cloud.x[:cloud.n], bbox)

    def advance_psi(self) -> None:
        """The model's coefficients on the coefficient set (ghosts: their parents', the flux
        mirrored), then one psi step on the active points: Eq. 29, or (KR3) with ``W0``,
        ``eps4`` for ``eps_bar``, ``delta`` (:data:`sphpf.solvers.sph_pfm3d.ANISOTROPY`)."""
        p = self.params
        row_of, index, length, dNdx, dNdy, lap = self.stencil_rows
        dNdz = self.stencil_dNdz
        eps4, W0 = ANISOTROPY[p.name](p)
        row_coefficients3d(self.psi, self.coefficient, row_of, index, length, dNdx, dNdy,
                           dNdz, self.walls, float(eps4), float(W0), self.crystal, self._coef)
        mirror_parent_rows(self._coef, self.all_ghosts, self.ghost_parent, self.ghost_signs)
        rows = (self.psi, self.T_band, self.active, row_of, index, length, dNdx, dNdy, dNdz,
                lap, self._coef, self.dt_psi)
        if p.name == "karma_rappel":
            row_advance3d_kr(*rows, float(p.tau0), float(p.W0), float(p.coupling),
                             self._psi_out, self.dpsi)
            return
        row_advance3d(*rows, float(p.tau), float(p.alpha), float(p.gamma0), self._psi_out,
                      self.dpsi)

    def set_stencil_rows(self, rows) -> None:
        super().set_stencil_rows(rows)
        self.stencil_dNdz = rows.dNdz
