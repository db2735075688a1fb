"""The 3D finite-difference baseline of Karma and Rappel's model (:mod:`sphpf.models.karma_rappel`,
(KR1c), (KR3), (KR4)) and of Kobayashi's (:mod:`sphpf.models.kobayashi`, Eq. 26 cubic in
3D, Eq. 29 in divergence form, Eqs. 31-32): phi and U (psi and T) on a cell-centred grid of
a box, every face a mirror.

Discretization, the 2D baseline's (:mod:`sphpf.solvers.fd`) in one more dimension:

- ``nx x ny x nz`` cubic cells of side ``dx`` from ``origin``; fields stored as ``f[k, j, i]``
  at ``(x_i, y_j, z_k)``, ``x_i = x0 + (i + 1/2) dx``, inside a one-cell ghost layer;
- zero flux (a wall, or a symmetry plane: the octant's three faces at the origin) by mirrored
  cells, a ghost equal to its interior neighbour (edges and corners mirrored twice);
- (KR3) in flux form, ``div(W^2 grad phi) + div A`` with ``A = |grad phi|^2 W dW/d(grad
  phi)`` (:func:`sphpf.models.karma_rappel.cubic_anisotropy`): ``W``, ``A`` at cell centres
  from central-difference gradients rotated into the crystal's frame (``rotation``, a 3 x 3
  matrix taking lab vectors to crystal ones, :func:`crystal_rotation`);
  ``div(W^2 grad phi)`` as ``sum_n w_n (W^2_c + W^2_n) / 2 (phi_n - phi_c) / dx^2`` over the
  7-point (``w = 1`` on the 6 faces) or the isotropic 19-point stencil (``w = 1/3`` on the
  faces, ``1/6`` on the 12 edges: truncation ``dx^2 / 12 lap^2``, free of grid direction,
  the 3D counterpart of the 2D 9-point one), ``div A`` by central differences of the cell
  values (face averages), ``A_x`` odd across x faces (and so on): zero flux on every face;
- (KR4) ``dU/dt = D lap U + 1/2 dphi/dt`` with the same stencil's plain Laplacian;
- explicit Euler of both from the old fields, ``tau(n) = tau0 W^2 / W0^2`` (KR1).

Kobayashi's model takes the same coefficient pass (:func:`_coefficients`, one function for
both: ``W0 -> eps_bar``, ``eps4 -> delta``, so ``W2`` holds ``eps^2`` and ``flux`` the
``|grad psi|^2 eps deps/d(grad psi)`` of Eq. 29's divergence form) and its own update
(:func:`_euler_update_kobayashi`: tau constant, the driving force of Eq. 25, ``div(k grad
T)`` with Eq. 32's ``k`` over the same stencil, the latent heat ``K dpsi``). :func:`step`
picks the update by the parameters' model name (:data:`MODEL_STEPS`), :func:`stable_dt` the
model's cubic limits (:data:`DT_LIMITS`), as the 2D :mod:`sphpf.solvers.fd` does.

With a field uniform along z and a rotation about z, every z term vanishes and the step is the
2D baseline's to rounding, the 7-point one its 5-point step, the 19-point one its 9-point
step (an x-z edge pair equals the x face pair there: ``1/3 + 2/6 = 2/3`` on axes, ``1/6``
on diagonals): ``n_x^4 + n_y^4 = (3 + cos 4 theta) / 4`` makes (KR1c) the 2D (KR1) with
mode 4, and ``A`` the 2D cross fluxes (the tests check it).

Stability: the mirrored 7-point Laplacian has ``rho <= 12 / dx^2`` (the checkerboard), the
19-point one ``16 / (3 dx^2)`` (the mode ``(pi, pi, 0)``); the limits are those of
:func:`sphpf.models.karma_rappel.explicit_dt_limits_cubic` at these radii and gradient radius
``1 / dx`` (Kobayashi's: :func:`sphpf.models.kobayashi.explicit_dt_limits_cubic`).
Numba kernels (``cache=True``, float64, one signature each) write into
preallocated buffers; :func:`step` swaps them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numba import prange

from sphpf import ConfigError
from sphpf.models import karma_rappel, kobayashi
from sphpf.models.karma_rappel import KarmaRappelParams, cubic_anisotropy
from sphpf.models.kobayashi import KobayashiParams

#: Largest |eigenvalue| of each discrete Laplacian, times dx^2.
LAPLACIAN_RADIUS = {7: 12.0, 19: 16.0 / 3.0}
#: Stencil weights (face, edge) of each Laplacian.
LAPLACIAN_WEIGHTS = {7: (1.0, 0.0), 19: (1.0 / 3.0, 1.0 / 6.0)}


@dataclass(frozen=True)
class Grid3:
    """Uniform cell-centred grid of ``nx x ny x nz`` cubic cells of side ``dx``."""

    nx: int
    ny: int
    nz: int
    dx: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if min(self.nx, self.ny, self.nz) < 3:
            raise ConfigError(f"grid needs nx, ny, nz >= 3, got {self.nx}, {self.ny}, {self.nz}")
        if not self.dx > 0:
            raise ConfigError(f"grid spacing dx must be > 0, got {self.dx}")

    def axis(self, k: int) -> np.ndarray:
        """Cell-centre coordinates along axis ``k`` (0: x, 1: y, 2: z)."""
        count = (self.nx, self.ny, self.nz)[k]
        return self.origin[k] + (np.arange(count) + 0.5) * self.dx

    @property
    def shape(self) -> tuple[int, int, int]:
        """The interior fields' shape, ``(nz, ny, nx)``."""
        return (self.nz, self.ny, self.nx)

    def centres(self) -> np.ndarray:
        """Cell centres as ``(nx ny nz, 3)`` points, x fastest (the fields' ravel order)."""
        z, y, x = np.meshgrid(self.axis(2), self.axis(1), self.axis(0), indexing="ij")
        return np.column_stack([x.ravel(), y.ravel(), z.ravel()])


@dataclass
class State3:
    """Padded fields and the work buffers of one explicit step (no allocation per step);
    ``psi`` and ``T`` hold phi and U, as the 2D :class:`sphpf.solvers.fd.State`'s."""

    psi: np.ndarray
    T: np.ndarray
    psi_new: np.ndarray
    T_new: np.ndarray
    W2: np.ndarray
    flux: np.ndarray  # (3, nz + 2, ny + 2, nx + 2): the lab-frame A of (KR3)
    heat_coefficient: np.ndarray  # Kobayashi's k(psi) of Eq. 32 (Karma-Rappel: unused)
    step: int = 0
    t: float = 0.0

    @property
    def psi_interior(self) -> np.ndarray:
        """View of the interior phi, shape (nz, ny, nx)."""
        return self.psi[1:-1, 1:-1, 1:-1]

    @property
    def T_interior(self) -> np.ndarray:
        """View of the interior U, shape (nz, ny, nx)."""
        return self.T[1:-1, 1:-1, 1:-1]


def new_state(phi0: np.ndarray, U0: np.ndarray) -> State3:
    """Pad initial fields of shape (nz, ny, nx) with mirrored ghosts and allocate buffers."""
    phi0 = np.asarray(phi0, dtype=np.float64)
    U0 = np.asarray(U0, dtype=np.float64)
    if phi0.shape != U0.shape or phi0.ndim != 3:
        raise ConfigError(f"phi0 and U0 must be equal 3D shapes, got {phi0.shape}, {U0.shape}")
    padded = tuple(n + 2 for n in phi0.shape)
    phi, U = np.zeros(padded), np.zeros(padded)
    phi[1:-1, 1:-1, 1:-1], U[1:-1, 1:-1, 1:-1] = phi0, U0
    fill_mirror_ghosts(phi)
    fill_mirror_ghosts(U)
    return State3(psi=phi, T=U, psi_new=phi.copy(), T_new=U.copy(), W2=np.zeros(padded),
                  flux=np.zeros((3, *padded)), heat_coefficient=np.ones(padded))


def crystal_rotation(theta0: float) -> np.ndarray:
    """The matrix taking lab vectors to the frame of a crystal turned by ``theta0`` (radians)
    about z: its [100] axis at ``theta0`` from x, as (KR1)'s ``theta - theta0`` in 2D."""
    c, s = math.cos(theta0), math.sin(theta0)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


#: the 3D stencil a ``solver.laplacian`` names: 7 and 19 themselves, and the 2D names as
#: their analogues (5, nearest neighbours: 7; 9, the isotropic compact stencil: 19), so the
#: FD default (9) runs a 3D geometry with the isotropic stencil
STENCIL_3D = {5: 7, 7: 7, 9: 19, 19: 19}


def check_laplacian(laplacian: int) -> None:
    if laplacian not in LAPLACIAN_RADIUS:
        raise ConfigError(f"solver.laplacian must be 7 or 19 in 3D, got {laplacian!r}")


#: Each model's explicit limits of the cubic form in 3D, by its name (``params.name``).
DT_LIMITS = {"karma_rappel": karma_rappel.explicit_dt_limits_cubic,
             "kobayashi": kobayashi.explicit_dt_limits_cubic}


def stable_dt(params: KarmaRappelParams | KobayashiParams, dx: float,
              laplacian: int = 19) -> dict[str, float]:
    """Explicit stable time steps: ``heat``, ``phase_field`` and ``dt_max`` (the smaller) of
    the model's cubic limits (:data:`DT_LIMITS`) at this Laplacian's radius."""
    check_laplacian(laplacian)
    limits = DT_LIMITS[params.name](params, LAPLACIAN_RADIUS[laplacian] / dx**2, 1.0 / dx)
    limits["dt_max"] = min(limits["heat"], limits["phase_field"])
    return limits


def check_dt(params: KarmaRappelParams | KobayashiParams, dx: float, dt: float,
             laplacian: int) -> None:
    """Refuse a dt on or above an explicit limit of :func:`stable_dt`, naming it."""
    if not dt > 0:
        raise ConfigError(f"dt must be > 0, got {dt}")
    limits = stable_dt(params, dx, laplacian)
    heat = f"D = {params.diffusivity:.6g}" if params.name == "karma_rappel" else \
        f"k_max = {params.conductivity_max:.6g}"
    for key in ("heat", "phase_field"):
        if dt >= (1.0 - 1e-9) * limits[key]:
            raise ConfigError(
                f"dt = {dt:.6g} is not below the explicit {key.replace('_', '-')} limit "
                f"{limits[key]:.6g} of the 3D grid ({laplacian}-point Laplacian, dx = "
                f"{dx:.6g}, {heat}); take dt < {limits[key]:.6g}")


@numba.njit(cache=True)
def fill_mirror_ghosts(f):
    """Zero-gradient ghosts, one axis after the other (edges and corners mirrored twice)."""
    nz, ny, nx = f.shape[0] - 2, f.shape[1] - 2, f.shape[2] - 2
    for k in range(1, nz + 1):
        for j in range(1, ny + 1):
            f[k, j, 0] = f[k, j, 1]
            f[k, j, nx + 1] = f[k, j, nx]
    for k in range(1, nz + 1):
        for i in range(nx + 2):
            f[k, 0, i] = f[k, 1, i]
            f[k, ny + 1, i] = f[k, ny, i]
    for j in range(ny + 2):
        for i in range(nx + 2):
            f[0, j, i] = f[1, j, i]
            f[nz + 1, j, i] = f[nz, j, i]


@numba.njit(cache=True)
def _odd_flux_ghosts(flux):
    """``A_x`` odd across the x faces, ``A_y`` across y, ``A_z`` across z: the face average of
    the central difference is then zero, no flux through a wall (the 2D ``a``, ``b``)."""
    nz, ny, nx = flux.shape[1] - 2, flux.shape[2] - 2, flux.shape[3] - 2
    for k in range(1, nz + 1):
        for j in range(1, ny + 1):
            flux[0, k, j, 0] = -flux[0, k, j, 1]
            flux[0, k, j, nx + 1] = -flux[0, k, j, nx]
        for i in range(1, nx + 1):
            flux[1, k, 0, i] = -flux[1, k, 1, i]
            flux[1, k, ny + 1, i] = -flux[1, k, ny, i]
    for j in range(1, ny + 1):
        for i in range(1, nx + 1):
            flux[2, 0, j, i] = -flux[2, 1, j, i]
            flux[2, nz + 1, j, i] = -flux[2, nz, j, i]


@numba.njit(cache=True, parallel=True)
def _coefficients(phi, dx, eps4, W0, rotation, W2, flux):
    """``W^2`` and the lab-frame ``A`` of (KR1c)-(KR3) at every cell, with their ghosts;
    with ``(eps4, W0) = (delta, eps_bar)`` Kobayashi's ``eps^2`` and flux (module
    docstring)."""
    nz, ny, nx = phi.shape[0] - 2, phi.shape[1] - 2, phi.shape[2] - 2
    inv_2dx = 0.5 / dx
    R = rotation
    for k in prange(1, nz + 1):
        for j in range(1, ny + 1):
            for i in range(1, nx + 1):
                gx = (phi[k, j, i + 1] - phi[k, j, i - 1]) * inv_2dx
                gy = (phi[k, j + 1, i] - phi[k, j - 1, i]) * inv_2dx
                gz = (phi[k + 1, j, i] - phi[k - 1, j, i]) * inv_2dx
                c0 = R[0, 0] * gx + R[0, 1] * gy + R[0, 2] * gz  # crystal frame
                c1 = R[1, 0] * gx + R[1, 1] * gy + R[1, 2] * gz
                c2 = R[2, 0] * gx + R[2, 1] * gy + R[2, 2] * gz
                W, a0, a1, a2 = cubic_anisotropy(c0, c1, c2, eps4, W0)
                W2[k, j, i] = W * W
                flux[0, k, j, i] = R[0, 0] * a0 + R[1, 0] * a1 + R[2, 0] * a2  # back: R^T A
                flux[1, k, j, i] = R[0, 1] * a0 + R[1, 1] * a1 + R[2, 1] * a2
                flux[2, k, j, i] = R[0, 2] * a0 + R[1, 2] * a1 + R[2, 2] * a2
    # W^2 only weighs face differences, which vanish across a mirrored face: copy it.
    fill_mirror_ghosts(W2)
    _odd_flux_ghosts(flux)


@numba.njit(cache=True, inline="always")
def _pair(f, c, k, j, i, dk, dj, di):
    """``(c_c + c_n) (f_n - f_c)`` summed over the neighbour ``(dk, dj, di)`` and its
    opposite (summed in pairs, so that a mirror-symmetric field stays symmetric)."""
    fc, cc = f[k, j, i], c[k, j, i]
    return ((cc + c[k + dk, j + dj, i + di]) * (f[k + dk, j + dj, i + di] - fc)
            + (cc + c[k - dk, j - dj, i - di]) * (f[k - dk, j - dj, i - di] - fc))


@numba.njit(cache=True, inline="always")
def _div_flux(f, c, k, j, i, w_face, w_edge):
    """``dx^2 div(c grad f)`` at (k, j, i) over the 7- or 19-point stencil."""
    faces = _pair(f, c, k, j, i, 0, 0, 1) + _pair(f, c, k, j, i, 0, 1, 0) \
        + _pair(f, c, k, j, i, 1, 0, 0)
    total = w_face * faces
    if w_edge != 0.0:
        edges = (_pair(f, c, k, j, i, 0, 1, 1) + _pair(f, c, k, j, i, 0, 1, -1)
                 + _pair(f, c, k, j, i, 1, 0, 1) + _pair(f, c, k, j, i, 1, 0, -1)
                 + _pair(f, c, k, j, i, 1, 1, 0) + _pair(f, c, k, j, i, 1, -1, 0))
        total += w_edge * edges
    return 0.5 * total


@numba.njit(cache=True)
def _centred_divergence(flux, k, j, i):
    """``2 dx div A`` at cell ``(k, j, i)`` by central differences of the cell fluxes (both
    models' anisotropic term)."""
    return ((flux[0, k, j, i + 1] - flux[0, k, j, i - 1])
            + (flux[1, k, j + 1, i] - flux[1, k, j - 1, i])
            + (flux[2, k + 1, j, i] - flux[2, k - 1, j, i]))


@numba.njit(cache=True, parallel=True)
def _euler_update(phi, U, W2, flux, dx, dt, tau0, W0, coupling, diffusivity, w_face, w_edge,
                  unit, phi_new, U_new):
    """One explicit Euler step of (KR3) and (KR4) into ``phi_new``, ``U_new`` (``unit``, all
    ones, makes ``_div_flux`` the plain Laplacian of U)."""
    nz, ny, nx = phi.shape[0] - 2, phi.shape[1] - 2, phi.shape[2] - 2
    inv_dx2 = 1.0 / (dx * dx)
    inv_2dx = 0.5 / dx
    for k in prange(1, nz + 1):
        for j in range(1, ny + 1):
            for i in range(1, nx + 1):
                diffusion = _div_flux(phi, W2, k, j, i, w_face, w_edge) * inv_dx2
                div_A = _centred_divergence(flux, k, j, i) * inv_2dx
                dphi = karma_rappel.phase_field_increment(
                    diffusion, div_A, phi[k, j, i], U[k, j, i], W2[k, j, i], dt, tau0, W0,
                    coupling)
                phi_new[k, j, i] = phi[k, j, i] + dphi
                lap_U = _div_flux(U, unit, k, j, i, w_face, w_edge) * inv_dx2
                U_new[k, j, i] = U[k, j, i] + karma_rappel.temperature_increment(
                    lap_U, dphi, dt, diffusivity)
    fill_mirror_ghosts(phi_new)
    fill_mirror_ghosts(U_new)


@numba.njit(cache=True, parallel=True)
def _conductivities(psi, conductivity_liquid, conductivity_solid, k):
    """Eq. 32's ``k(psi)`` at every cell, ghosts included (psi's are mirrored already)."""
    for a in prange(psi.shape[0]):
        for b in range(psi.shape[1]):
            for c in range(psi.shape[2]):
                k[a, b, c] = kobayashi.conductivity(psi[a, b, c], conductivity_liquid,
                                                    conductivity_solid)


@numba.njit(cache=True, parallel=True)
def _euler_update_kobayashi(psi, T, eps2, flux, k, dx, dt, tau, alpha, gamma0, T_eq,
                            latent_heat, w_face, w_edge, psi_new, T_new):
    """One explicit Euler step of Eq. 29 in divergence form and of Eq. 31 into
    ``psi_new``, ``T_new``: the spatial operators of :func:`_euler_update` with ``eps2`` for
    ``W^2`` and ``k`` for U's unit coefficient, Kobayashi's pointwise increments."""
    nz, ny, nx = psi.shape[0] - 2, psi.shape[1] - 2, psi.shape[2] - 2
    inv_dx2 = 1.0 / (dx * dx)
    inv_2dx = 0.5 / dx
    for kk in prange(1, nz + 1):
        for j in range(1, ny + 1):
            for i in range(1, nx + 1):
                diffusion = _div_flux(psi, eps2, kk, j, i, w_face, w_edge) * inv_dx2
                div_A = _centred_divergence(flux, kk, j, i) * inv_2dx
                dpsi = kobayashi.phase_field_increment(diffusion, div_A, psi[kk, j, i],
                                                       T[kk, j, i], dt, tau, alpha, gamma0,
                                                       T_eq)
                psi_new[kk, j, i] = psi[kk, j, i] + dpsi
                heat = _div_flux(T, k, kk, j, i, w_face, w_edge) * inv_dx2
                T_new[kk, j, i] = T[kk, j, i] + kobayashi.temperature_increment(
                    heat, dpsi, dt, latent_heat)
    fill_mirror_ghosts(psi_new)
    fill_mirror_ghosts(T_new)


def _step_karma_rappel(state: State3, params: KarmaRappelParams, dx: float, dt: float,
                       laplacian: int, rotation: np.ndarray, unit: np.ndarray) -> None:
    _coefficients(state.psi, float(dx), float(params.eps4), float(params.W0), rotation,
                  state.W2, state.flux)
    w_face, w_edge = LAPLACIAN_WEIGHTS[laplacian]
    _euler_update(state.psi, state.T, state.W2, state.flux, float(dx), float(dt),
                  float(params.tau0), float(params.W0), float(params.coupling),
                  float(params.diffusivity), w_face, w_edge, unit, state.psi_new, state.T_new)


def _step_kobayashi(state: State3, params: KobayashiParams, dx: float, dt: float,
                    laplacian: int, rotation: np.ndarray, unit: np.ndarray) -> None:
    # eps(n) of the cubic Eq. 26 is (KR1c)'s W(n) with W0 = eps_bar, eps4 = delta
    _coefficients(state.psi, float(dx), float(params.delta), float(params.eps_bar), rotation,
                  state.W2, state.flux)
    _conductivities(state.psi, float(params.conductivity_liquid),
                    float(params.conductivity_solid), state.heat_coefficient)
    w_face, w_edge = LAPLACIAN_WEIGHTS[laplacian]
    _euler_update_kobayashi(state.psi, state.T, state.W2, state.flux, state.heat_coefficient,
                            float(dx), float(dt), float(params.tau), float(params.alpha),
                            float(params.gamma0), kobayashi.T_EQ, float(params.latent_heat),
                            w_face, w_edge, state.psi_new, state.T_new)


#: The update of each model, by its name (``params.name``, :data:`sphpf.models.MODELS`).
MODEL_STEPS = {"karma_rappel": _step_karma_rappel, "kobayashi": _step_kobayashi}


def step(state: State3, params: KarmaRappelParams | KobayashiParams, dx: float, dt: float,
         laplacian: int, rotation: np.ndarray, unit: np.ndarray) -> None:
    """Advance ``state`` by one explicit Euler step (in place; swaps the field buffers), by
    the update of the parameters' model (:data:`MODEL_STEPS`). ``unit``: an all-ones array
    of the padded shape (:func:`ones_like`, U's coefficient in (KR4)). No dt check here:
    the stepper checks it once (:func:`check_dt`)."""
    MODEL_STEPS[params.name](state, params, dx, dt, laplacian, rotation, unit)
    state.psi, state.psi_new = state.psi_new, state.psi
    state.T, state.T_new = state.T_new, state.T
    state.step += 1
    state.t = state.step * dt


def ones_like(state: State3) -> np.ndarray:
    """The all-ones coefficient of U's plain Laplacian (KR4)."""
    return np.ones_like(state.psi)


def run(params: KarmaRappelParams | KobayashiParams, grid: Grid3, phi0: np.ndarray, U0: np.ndarray,
        dt: float, steps: int, laplacian: int, rotation: np.ndarray | None = None) -> State3:
    """``steps`` explicit steps from ``(phi0, U0)`` (a plain loop for tests and benchmarks;
    runs go through the driver's ``grid3d`` stepper). ``rotation``: :func:`crystal_rotation`
    of ``params.theta0`` when None."""
    check_dt(params, grid.dx, dt, laplacian)
    rotation = crystal_rotation(params.theta0) if rotation is None else rotation
    state = new_state(phi0, U0)
    unit = ones_like(state)
    for _ in range(steps):
        step(state, params, grid.dx, dt, laplacian, rotation, unit)
    return state
