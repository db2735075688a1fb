"""The Numba kernels of the particle step (:mod:`sphpf.solvers.sph_pfm`, Eqs. 37-38): the ghost
fill, the coefficient pass, each model's fused update, the extra heat substep, the range check.
Pure functions over arrays, parallel over particles (or blocks of them), allocating nothing.
"""

from __future__ import annotations

import math

from numba import njit, prange

from sphpf.models import karma_rappel
from sphpf.models.kobayashi import (
    T_EQ,
    anisotropy_of_gradient,
    conductivity,
    phase_field_increment,
)
from sphpf.solvers.bulk import neighbours_match


@njit(cache=True, parallel=True)
def fill_ghosts(field, n_domain, ghost_indptr, ghost_indices, ghost_weights):
    """``field[n_domain + g] = sum_p G_gp field[p]`` (Eq. 90 for a parent map)."""
    for g in prange(ghost_indptr.shape[0] - 1):
        acc = 0.0
        for p in range(ghost_indptr[g], ghost_indptr[g + 1]):
            acc += ghost_weights[p] * field[ghost_indices[p]]
        field[n_domain + g] = acc


@njit(cache=True, parallel=True)
def fill_ghost_coefficients(coef, n_domain, ghost_indptr, ghost_indices, ghost_weights,
                            reflection):
    """:func:`fill_ghosts` for the three coefficients ``(c, a, b)`` in one pass over a ghost's
    weights (each sum in the order its own pass would take), the flux reflected:
    ``c = eps^2`` is even across a wall, the anisotropic flux ``F = (-a, b)`` (the cross terms
    are ``div F``) is a vector whose normal component is odd, so a ghost's is ``F_g = R_g G F``
    with ``R_g = [[r0, r1], [r1, r2]] = reflection[g]`` (``I - 2 n n^T`` across its wall,
    ``-I`` for a point image at a corner): ``a_g = r0 A - r1 B``, ``b_g = -r1 A + r2 B`` of
    the mapped values ``A = (G a)_g``, ``B = (G b)_g``."""
    for g in prange(ghost_indptr.shape[0] - 1):
        acc0 = 0.0
        acc1 = 0.0
        acc2 = 0.0
        for p in range(ghost_indptr[g], ghost_indptr[g + 1]):
            j = ghost_indices[p]
            w = ghost_weights[p]
            acc0 += w * coef[j, 0]
            acc1 += w * coef[j, 1]
            acc2 += w * coef[j, 2]
        r0, r1, r2 = reflection[g, 0], reflection[g, 1], reflection[g, 2]
        coef[n_domain + g, 0] = acc0
        coef[n_domain + g, 1] = r0 * acc1 - r1 * acc2
        coef[n_domain + g, 2] = r2 * acc2 - r1 * acc1


@njit(cache=True, inline="always")
def _equal_row(psi, psi_i, start, end, indices):
    """Every neighbour of the row ``start:end`` holds ``psi_i``."""
    for p in range(start, end):
        if psi[indices[p]] != psi_i:
            return False
    return True


@njit(cache=True, inline="always")
def _snapped_increment(value, increment, bulk_low, bulk_high, tolerance):
    """``increment`` of ``value``, or, where ``value + increment`` is within ``tolerance`` of
    a bulk value, the increment that lands on it exactly (so that the bulk stays exactly
    flat, and the latent heat booked is that of the change made; tolerance 0: no change)."""
    new = value + increment
    snapped = new
    if abs(new - bulk_low) <= tolerance:
        snapped = bulk_low
    elif abs(new - bulk_high) <= tolerance:
        snapped = bulk_high
    return increment if snapped == new else snapped - value


@njit(cache=True, parallel=True)
def coefficients(psi, n_domain, indptr, indices, dNdx, dNdy, eps_bar, delta, mode, rotation,
                  bulk_low, bulk_high, block_size, block_indptr, block_indices,
                  block_reads_ghost, block_state, level_coef, coef, level, block_level):
    """``coef[i] = (eps^2, a, b)`` with the anisotropy products a = eps eps' psi_y,
    b = eps eps' psi_x (Eqs. 19, 26-27), interleaved so that the next pass gathers one row.

    ``rotation[i] = (cos, sin)(mode theta0_i)``: several grains each keep their own
    orientation.

    ``level[i] = 1`` where psi_i is a bulk value (``bulk_low``, ``bulk_high``: 0 and 1, or
    phi = -1 and 1) held by every neighbour: there the gradient is exactly zero (the weights
    are not read), so are the products a and b; :func:`advance_kobayashi` skips Eq. 37's
    sums on a row of such points. Ghost points keep ``level = 0``. A block whose neighbour
    blocks all hold its well (``block_state``, :mod:`sphpf.solvers.bulk`) is level without a
    look at its rows; ``block_level[b] = 1`` where every row of block b is level. A level
    row's coefficients are those at a zero gradient, ``level_coef`` (:func:`level_coefficients`):
    copied, not recomputed."""
    for b in prange(block_state.shape[0]):
        level_block = (not block_reads_ghost[b]) and neighbours_match(
            block_state, block_indptr, block_indices, b)
        all_level = True
        for i in range(b * block_size, min(n_domain, (b + 1) * block_size)):
            psi_i = psi[i]
            # the sum below would give exactly +0.0 on a level point
            flat = level_block or ((psi_i == bulk_low or psi_i == bulk_high)
                                   and _equal_row(psi, psi_i, indptr[i], indptr[i + 1],
                                                  indices))
            level[i] = flat
            all_level &= flat
            if flat:
                for c in range(3):
                    coef[i, c] = level_coef[i, c]
                continue
            gx = 0.0
            gy = 0.0
            for p in range(indptr[i], indptr[i + 1]):
                d = psi[indices[p]] - psi_i
                gx += d * dNdx[p]
                gy += d * dNdy[p]
            _coefficient_row(gx, gy, eps_bar, delta, mode, rotation, i, coef)
        block_level[b] = all_level


@njit(cache=True, inline="always")
def _coefficient_row(gx, gy, eps_bar, delta, mode, rotation, i, coef):
    """``coef[i]`` of :func:`coefficients` from the gradient ``(gx, gy)`` at point i."""
    eps, deps = anisotropy_of_gradient(gx, gy, eps_bar, delta, mode, rotation[i, 0],
                                       rotation[i, 1])
    coef[i, 0] = eps * eps
    coef[i, 1] = eps * deps * gy
    coef[i, 2] = eps * deps * gx


@njit(cache=True)
def level_coefficients(n_domain, eps_bar, delta, mode, rotation, coef):
    """:func:`coefficients`' values at a zero gradient (a level point's), bit for bit:
    Eq. 26 at theta = 0 with each point's orientation, and products a = b = 0."""
    for i in range(n_domain):
        _coefficient_row(0.0, 0.0, eps_bar, delta, mode, rotation, i, coef)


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
def advance_kobayashi(psi, T, n_domain, indptr, indices, dNdx, dNdy, lap, coef, dt, dt_heat, tau,
             alpha, gamma0, latent_heat, k_liquid, k_solid, level, block_size, block_indptr,
             block_indices, block_reads_ghost, block_level, bulk_low, bulk_high,
             bulk_tolerance, psi_new, T_new, dpsi):
    """Eq. 37 for psi over ``dt`` and, fused in the same pass over the pairs, the first heat
    substep of Eq. 38 over ``dt_heat`` with the latent source ``latent_heat dpsi``.

    A row whose point and neighbours are all ``level`` (:func:`coefficients`) has Eq. 37's
    right-hand side exactly zero (no differences, no products, and the reaction vanishes at
    psi = 0 or 1): it takes the heat step only, bit for bit the fused loop's ("model only
    what a scene needs", issue 10); a block whose neighbour blocks are all level has only
    such rows. A new psi within ``bulk_tolerance`` of a bulk value is set to it
    (:func:`_snapped_increment`), its latent heat that of the change made."""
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
                increment = _snapped_increment(psi_i, increment, bulk_low, bulk_high,
                                               bulk_tolerance)
            heat *= 0.5
            psi_new[i] = psi_i + increment
            dpsi[i] = increment
            T_new[i] = T_i + dt_heat * heat + latent_heat * increment


@njit(cache=True, parallel=True)
def advance_karma_rappel(phi, U, n_domain, indptr, indices, dNdx, dNdy, lap, coef, dt,
                          dt_heat, tau0, W0, coupling, diffusivity, latent, level, block_size,
                          block_indptr, block_indices, block_reads_ghost, block_level, bulk_low,
                          bulk_high, bulk_tolerance, phi_new, U_new, dphi):
    """(KR3) for phi over ``dt`` and, fused in the same pass, the first heat substep of (KR4)
    over ``dt_heat`` with the latent source ``latent dphi``: the pair sums of
    :func:`advance_kobayashi` (``coef[:, 0]`` is ``W^2``), a uniform diffusivity D; flat bulk rows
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
                increment = _snapped_increment(phi_i, increment, bulk_low, bulk_high,
                                               bulk_tolerance)
            phi_new[i] = phi_i + increment
            dphi[i] = increment
            U_new[i] = U_i + dt_heat * diffusivity * heat + latent * increment


@njit(cache=True, parallel=True)
def heat_substep(T, psi, n_domain, indptr, indices, lap, dt_heat, latent_heat, dpsi,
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
def first_bad(psi, T, n_domain, psi_low, psi_high):
    for i in range(n_domain):
        if not (psi_low <= psi[i] <= psi_high) or not math.isfinite(T[i]):
            return i
    return -1
