"""The narrow band's Numba kernels (paper section 3, steps 2-5), pure functions over the
key grid's flat arrays and the domain particles' CSR rows, stepped by
:class:`sphpf.solvers.band.BandStepper`: Eq. 34 to the nodes and its transpose for the
latent heat, Eq. 37's coefficients and step (and KR3's) with one lattice stencil, the wall
ghosts' refresh, the domain particles' heat sweep (Eq. 38 without its source), U on the
band's nodes (KR4), and the rebuild and blow-up predicates.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from sphpf.models import karma_rappel
from sphpf.models.kobayashi import (
    T_EQ,
    anisotropy_of_gradient,
    conductivity,
    phase_field_increment,
)


@njit(cache=True, parallel=True)
def interpolate_rows(T, nodes, row_of, index, weight, out):
    """Eq. 34 at each node: ``out[k] = sum_m weight[r, m] T[index[r, m]]``, r = row_of[node]."""
    for k in prange(nodes.shape[0]):
        r = row_of[nodes[k]]
        acc = 0.0
        for m in range(index.shape[1]):
            acc += weight[r, m] * T[index[r, m]]
        out[k] = acc


#: node chunks of :func:`deposit_latent`: a fixed number, so that its sums (and a run's T)
#: are the same on any number of threads
DEPOSIT_CHUNKS = 4


@njit(cache=True, parallel=True)
def deposit_latent(dpsi, nodes, row_of, index, weight, scale, node_volume, inverse_volume, T,
                   partial):
    """``T[d] += scale V_b dpsi_b W_bd / V_d``, the transpose of :func:`interpolate_rows`;
    returns what it deposited, ``scale sum_b V_b dpsi_b`` (the latent heat released).

    The nodes' rows scatter into shared particles, so each of the ``partial.shape[0]``
    chunks of nodes (in parallel) sums into its own row of ``partial`` (the scratch,
    ``(DEPOSIT_CHUNKS, len(inverse_volume))``), and the rows are added to T in chunk order."""
    chunks, count = partial.shape[0], nodes.shape[0]
    released = np.zeros(chunks)
    for c in prange(chunks):
        part = partial[c]
        part[:] = 0.0
        total = 0.0
        for k in range(c * count // chunks, (c + 1) * count // chunks):
            r = row_of[nodes[k]]
            s = scale * node_volume[nodes[k]] * dpsi[k]
            total += s
            for m in range(index.shape[1]):
                d = index[r, m]
                part[d] += s * weight[r, m] * inverse_volume[d]
        released[c] = total
    for d in prange(partial.shape[1]):
        acc = T[d]
        for c in range(chunks):
            acc += partial[c, d]
        T[d] = acc
    total = 0.0
    for c in range(chunks):
        total += released[c]
    return total


@njit(cache=True, parallel=True)
def band_coefficients(psi, nodes, offsets, dNdx, dNdy, eps_bar, delta, mode, rotation, coef):
    """``coef[g] = (eps^2, a = eps eps' psi_y, b = eps eps' psi_x)`` at ``nodes`` (Eq. 19 on
    the lattice; Eq. 26 by complex powers, ``rotation[g] = (cos, sin)(mode theta0_g)``:
    :func:`sphpf.models.kobayashi.anisotropy_of_gradient`). One row per node: the update
    reads a neighbour's three values from one cache line."""
    for k in prange(nodes.shape[0]):
        g = nodes[k]
        gx = 0.0
        gy = 0.0
        psi_g = psi[g]
        for o in range(offsets.shape[0]):
            d = psi[g + offsets[o]] - psi_g
            gx += d * dNdx[o]
            gy += d * dNdy[o]
        eps, deps = anisotropy_of_gradient(gx, gy, eps_bar, delta, mode, rotation[g, 0],
                                           rotation[g, 1])
        coef[g, 0] = eps * eps
        coef[g, 1] = eps * deps * gy
        coef[g, 2] = eps * deps * gx


@njit(cache=True, inline="always")
def _pair_sums(field, g, offsets, lap, dNdx, dNdy, coef):
    """At node ``g``: ``div(c grad f)`` in the ``(c_g + c_j) / 2`` form (Eq. 37) and the
    anisotropic cross terms ``-d/dx a + d/dy b`` (DESIGN note 3), over the shared stencil;
    ``coef[:, 0:3] = (c, a, b)``."""
    field_g = field[g]
    c_g, a_g, b_g = coef[g, 0], coef[g, 1], coef[g, 2]
    diffusion = 0.0
    cross = 0.0
    for o in range(offsets.shape[0]):
        j = g + offsets[o]
        diffusion += 0.5 * (c_g + coef[j, 0]) * lap[o] * (field[j] - field_g)
        cross += -(coef[j, 1] - a_g) * dNdx[o] + (coef[j, 2] - b_g) * dNdy[o]
    return diffusion, cross


@njit(cache=True, parallel=True)
def band_advance(psi, T_band, nodes, offsets, dNdx, dNdy, lap, coef, dt, tau, alpha,
                 gamma0, psi_out, dpsi):
    """One Euler step of Eq. 37 at the active nodes: ``psi_out[k]``, ``dpsi[k] +=``."""
    for k in prange(nodes.shape[0]):
        g = nodes[k]
        psi_g = psi[g]
        diffusion, cross = _pair_sums(psi, g, offsets, lap, dNdx, dNdy, coef)
        increment = phase_field_increment(diffusion, cross, psi_g, T_band[k], dt, tau, alpha,
                                          gamma0, T_EQ)
        psi_out[k] = psi_g + increment
        dpsi[k] += increment


@njit(cache=True, parallel=True)
def band_advance_kr(phi, U_band, nodes, offsets, dNdx, dNdy, lap, coef, dt, tau0, W0,
                    coupling, phi_out, dphi):
    """One Euler step of (KR3) at the active nodes, the pair sums of :func:`band_advance`
    (``coef[:, 0]``: W(n)^2 of (KR1), so ``tau(n) = tau0 W^2 / W0^2``)."""
    for k in prange(nodes.shape[0]):
        g = nodes[k]
        phi_g = phi[g]
        diffusion, cross = _pair_sums(phi, g, offsets, lap, dNdx, dNdy, coef)
        increment = karma_rappel.phase_field_increment(diffusion, cross, phi_g, U_band[k],
                                                       coef[g, 0], dt, tau0, W0, coupling)
        phi_out[k] = phi_g + increment
        dphi[k] += increment


@njit(cache=True)
def fill_wall_ghosts(psi, ghosts, indptr, indices, weights):
    """``psi[ghosts[k]] = sum_m weights[m] psi[indices[m]]`` over row k (inside nodes only)."""
    for k in range(ghosts.shape[0]):
        acc = 0.0
        for m in range(indptr[k], indptr[k + 1]):
            acc += weights[m] * psi[indices[m]]
        psi[ghosts[k]] = acc


@njit(cache=True)
def scatter(values, nodes, field):
    for k in range(nodes.shape[0]):
        field[nodes[k]] = values[k]


@njit(cache=True)
def _stencil_laplacian(U, g, offsets, lap):
    """The lattice stencil's ``lap U`` at key-grid node ``g`` (difference form)."""
    U_g = U[g]
    heat = 0.0
    for o in range(offsets.shape[0]):
        heat += lap[o] * (U[g + offsets[o]] - U_g)
    return heat


@njit(cache=True, parallel=True)
def fine_heat_advance(U, nodes, offsets, lap, dt, diffusivity, source, share, out):
    """U on the band (KR4, or Eq. 38 with one conductivity D) at the active nodes:
    ``out[k] = U_g + dt D lap U + share source_k``, with the lattice stencil's Laplacian
    (the psi step's) and ``source`` the psi change at node k."""
    for k in prange(nodes.shape[0]):
        g = nodes[k]
        out[k] = U[g] + dt * diffusivity * _stencil_laplacian(U, g, offsets, lap) + \
            share * source[k]


@njit(cache=True, parallel=True)
def fine_heat_rkl2_stage(U, nodes, offsets, lap, dt, diffusivity, source, share, current,
                         previous, start, increment0, mu, nu, mu_tilde, gamma_tilde, out):
    """One RKL2 stage of U on the band at the active nodes (``U`` holds ``current`` there):
    ``out = mu Y_{j-1} + nu Y_{j-2} + (1 - mu - nu) Y_0 + mu~ dt M(Y_{j-1}) + gamma~ dt
    M(Y_0)`` with ``dt M(Y) = dt D lap Y + share source`` (:func:`fine_heat_advance`'s
    increment) and ``increment0`` = ``dt M(Y_0)``, fused: one pass as an Euler substep."""
    for k in prange(nodes.shape[0]):
        increment = dt * diffusivity * _stencil_laplacian(U, nodes[k], offsets, lap) + \
            share * source[k]
        out[k] = (mu * current[k] + nu * previous[k] + (1.0 - mu - nu) * start[k]
                  + mu_tilde * increment + gamma_tilde * increment0[k])


@njit(cache=True, parallel=True)
def heat_advance(T, psi, n_domain, indptr, indices, lap, dt, k_liquid, k_solid, T_new):
    """``T_new = T + dt div(k grad T)`` on the domain particles (Eq. 38 without its source)."""
    for i in prange(n_domain):
        T_i = T[i]
        k_i = conductivity(psi[i], k_liquid, k_solid)
        heat = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            heat += 0.5 * (k_i + conductivity(psi[j], k_liquid, k_solid)) * lap[p] * \
                (T[j] - T_i)
        T_new[i] = T_i + dt * heat


@njit(cache=True, parallel=True)
def heat_advance_uniform(T, n_domain, indptr, indices, lap, dt, diffusivity, T_new):
    """``T_new = T + dt D lap T`` (KR4 without its source: one coefficient, no psi read)."""
    for i in prange(n_domain):
        T_i = T[i]
        heat = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            heat += lap[p] * (T[indices[p]] - T_i)
        T_new[i] = T_i + dt * diffusivity * heat


@njit(cache=True)
def any_diffuse(psi, nodes, low, high):
    """The rebuild predicate: some node has psi in (low, high) (Kobayashi: (tol, 1 - tol))."""
    for k in range(nodes.shape[0]):
        p = psi[nodes[k]]
        if low < p < high:
            return True
    return False


@njit(cache=True)
def first_bad(psi, nodes, T, n_domain, low, high):
    for k in range(nodes.shape[0]):
        if not (low <= psi[nodes[k]] <= high):
            return nodes[k]
    for i in range(n_domain):
        if not math.isfinite(T[i]):
            return -2 - i
    return -1
