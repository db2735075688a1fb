"""Finite-difference baseline for Kobayashi's model on a uniform grid (paper section 4.3), and
for Karma and Rappel's (:mod:`sphpf.models.karma_rappel`) with the same operators.

Discretization (Figs. 19-20 of the paper use such a solver):

- cell-centred grid on ``[x0, x0 + nx dx] x [y0, y0 + ny dx]``: ``x_i = x0 + (i + 1/2) dx``;
  fields are stored as ``f[j, i]`` at ``(x_i, y_j)`` inside a one-cell ghost layer, so the
  padded arrays are ``(ny + 2, nx + 2)``;
- zero flux (Eqs. 30, 33) by mirrored cells: a ghost equals its interior neighbour, which puts
  the zero-gradient condition exactly on the cell face;
- explicit Euler for psi and T together, both from the old fields (Kobayashi's scheme);
- Eq. 29 in Kobayashi's form ``tau dpsi/dt = div(eps^2 grad psi) - d/dx(eps eps' psi_y)
  + d/dy(eps eps' psi_x) + psi (1 - psi) (psi - 1/2 + m)``: ``theta``, ``eps``, ``eps'`` from
  central-difference gradients at cell centres; ``div(c grad f)`` in flux form
  ``sum_n w_n (c_c + c_n) / 2 (f_n - f_c) / dx^2`` over the 5-point (``w = 1``) or the
  isotropic 9-point stencil (``w = 2/3`` on axes, ``1/6`` on diagonals, whose truncation error
  is ``dx^2 / 12 lap^2 f``, free of grid direction); the cross terms by central differences
  of the cell products ``a = eps eps' psi_y`` and ``b = eps eps' psi_x``;
- the cross fluxes vanish on the walls too (``a`` odd across x walls, ``b`` odd across
  y walls), so the whole flux of Eq. 29 is zero there and the discrete phase field changes
  only by the reaction term;
- heat ``dT/dt = div(k grad T) + latent_heat dpsi/dt`` (DESIGN note 1, Eq. 32 for ``k``).

Stability: forward Euler needs ``dt * rho(L) * D < 2``. The mirrored 5-point Laplacian has
``rho <= 8 / dx^2`` (the heat limit ``dx^2 / (4 D)``), the 9-point one ``rho <= 16 / (3 dx^2)``
(``3 dx^2 / (8 D)``), both reached by the checkerboard mode. At the interface the latent heat
feeds a temperature error back at a rate up to ``f = K alpha gamma0 / (4 pi tau)``
(:func:`sphpf.models.kobayashi.latent_heat_feedback`), so the heat limit is
``2 / (rho D + f)``: at dx = 0.02 that is 8.23e-5 (5 points: the paper's dt = 1e-4 is refused,
DESIGN note 7b) and 1.134e-4 (9 points: 1e-4 passes). The limit itself is refused.

Hot loops are Numba kernels, parallel over rows, float64 only, writing into preallocated
buffers; :func:`step` swaps them.

Karma-Rappel (KR3)-(KR4): the same coefficient pass with ``eps_bar = W0``, ``delta = eps4``
(``eps`` is ``W(n)``, so ``eps2`` holds ``W^2`` and the cross fluxes ``W W' phi_{y,x}``) and a
uniform heat coefficient 1; its own update kernel takes ``tau(n) = tau0 W^2 / W0^2`` from
``eps2``, the reaction of (KR3), ``D lap U`` and the latent share ``dphi / 2``. :func:`step`
picks the update by the parameters' model name (:data:`MODEL_STEPS`), :func:`stable_dt` the
model's :func:`explicit_dt_limits`; ``psi`` and ``T`` hold phi and U.

The time loop with its records is :mod:`sphpf.solvers.fd_loop` (Kobayashi's diagnostics);
the Karma-Rappel benchmark runs through :mod:`sphpf.steppers.grid`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numba import prange

from sphpf import ConfigError, NumericalError
from sphpf.models import karma_rappel
from sphpf.models.karma_rappel import KarmaRappelParams
from sphpf.models.kobayashi import (
    T_EQ,
    KobayashiParams,
    anisotropy,
    conductivity,
    explicit_dt_limits,
    latent_heat_feedback,
    phase_field_increment,
    temperature_increment,
)

#: Largest |eigenvalue| of each discrete Laplacian, times dx^2 (at the checkerboard mode).
LAPLACIAN_RADIUS = {5: 8.0, 9: 16.0 / 3.0}
#: Stencil weights (axis, diagonal) of each Laplacian.
LAPLACIAN_WEIGHTS = {5: (1.0, 0.0), 9: (2.0 / 3.0, 1.0 / 6.0)}
#: The heat limit of each Laplacian as a formula, for messages.
HEAT_LIMIT_FORMULA = {5: "2 / (8 k_max / dx^2 + f)", 9: "2 / (16 k_max / (3 dx^2) + f)"}

#: The blow-up guard's admissible range of psi (Kobayashi's).
PSI_RANGE = (-0.1, 1.1)
#: The admissible range of the phase field of each model (by model name).
PHASE_RANGE = {"kobayashi": PSI_RANGE, "karma_rappel": karma_rappel.PHI_RANGE}


class BlowUpError(NumericalError):
    """The fields left the admissible range; ``result`` holds the records up to that step."""

    def __init__(self, message: str, step: int, position: tuple[float, float], result):
        super().__init__(message)
        self.step = step
        self.position = position
        self.result = result


@dataclass(frozen=True)
class Grid:
    """Uniform cell-centred grid of ``nx x ny`` square cells of side ``dx``."""

    nx: int
    ny: int
    dx: float
    x0: float = 0.0
    y0: float = 0.0

    def __post_init__(self) -> None:
        if self.nx < 3 or self.ny < 3:
            raise ConfigError(f"grid needs nx, ny >= 3, got nx={self.nx}, ny={self.ny}")
        if not self.dx > 0:
            raise ConfigError(f"grid spacing dx must be > 0, got {self.dx}")

    @property
    def x(self) -> np.ndarray:
        """Cell-centre x coordinates, shape (nx,)."""
        return self.x0 + (np.arange(self.nx) + 0.5) * self.dx

    @property
    def y(self) -> np.ndarray:
        """Cell-centre y coordinates, shape (ny,)."""
        return self.y0 + (np.arange(self.ny) + 0.5) * self.dx

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """Domain ``(x_min, x_max, y_min, y_max)``."""
        return (self.x0, self.x0 + self.nx * self.dx, self.y0, self.y0 + self.ny * self.dx)

    @property
    def centre(self) -> tuple[float, float]:
        """Centre of the domain."""
        x_min, x_max, y_min, y_max = self.bounds
        return (0.5 * (x_min + x_max), 0.5 * (y_min + y_max))


@dataclass
class State:
    """Padded fields and the work buffers of one explicit step (no allocation per step)."""

    psi: np.ndarray
    T: np.ndarray
    psi_new: np.ndarray
    T_new: np.ndarray
    eps2: np.ndarray
    flux_a: np.ndarray
    flux_b: np.ndarray
    heat_coefficient: np.ndarray
    step: int = 0
    t: float = 0.0

    @property
    def psi_interior(self) -> np.ndarray:
        """View of the interior phase field, shape (ny, nx)."""
        return self.psi[1:-1, 1:-1]

    @property
    def T_interior(self) -> np.ndarray:
        """View of the interior temperature, shape (ny, nx)."""
        return self.T[1:-1, 1:-1]


def new_state(psi0: np.ndarray, T0: np.ndarray) -> State:
    """Pad initial fields of shape (ny, nx) with a mirrored ghost layer and allocate buffers."""
    psi0 = np.asarray(psi0, dtype=np.float64)
    T0 = np.asarray(T0, dtype=np.float64)
    if psi0.shape != T0.shape or psi0.ndim != 2:
        raise ConfigError(f"psi0 and T0 must be equal 2D shapes, got {psi0.shape}, {T0.shape}")
    padded = (psi0.shape[0] + 2, psi0.shape[1] + 2)
    psi = np.zeros(padded)
    T = np.zeros(padded)
    psi[1:-1, 1:-1] = psi0
    T[1:-1, 1:-1] = T0
    fill_mirror_ghosts(psi)
    fill_mirror_ghosts(T)
    return State(
        psi=psi,
        T=T,
        psi_new=psi.copy(),
        T_new=T.copy(),
        eps2=np.zeros(padded),
        flux_a=np.zeros(padded),
        flux_b=np.zeros(padded),
        heat_coefficient=np.zeros(padded),
    )


def stable_dt(params: KobayashiParams | KarmaRappelParams, dx: float,
              laplacian: int = 9) -> dict[str, float]:
    """Explicit stable time steps of the FD scheme.

    Parameters
    ----------
    params
        Model parameters.
    dx
        Grid spacing.
    laplacian
        5 or 9 (stencil of ``div(c grad)``).

    Returns
    -------
    dict
        ``heat`` (``2 / (8 k_max / dx^2 + f)`` or ``2 / (16 k_max / (3 dx^2) + f)``, ``f``
        the latent heat's feedback), ``phase_field`` (Eq. 29's
        bound of :func:`sphpf.models.kobayashi.explicit_dt_limits` with central-difference
        gradients, radius ``1 / dx``) and ``dt_max``, the smaller. A dt must stay below it.
        Karma-Rappel parameters take :func:`sphpf.models.karma_rappel.explicit_dt_limits`
        (heat ``2 / (rho D + f)``, phase field with ``tau_min``) at the same radii.
    """
    check_laplacian(laplacian)
    limits_of = karma_rappel.explicit_dt_limits if isinstance(params, KarmaRappelParams) \
        else explicit_dt_limits
    limits = limits_of(params, LAPLACIAN_RADIUS[laplacian] / dx**2, 1.0 / dx)
    limits["dt_max"] = min(limits["heat"], limits["phase_field"])
    return limits


def check_dt(params: KobayashiParams, dx: float, dt: float, laplacian: int = 9) -> None:
    """Refuse a dt on or above an explicit limit, naming the limit and its value.

    Raises
    ------
    sphpf.ConfigError
        (a ``ValueError``) when ``dt >= (1 - 1e-9) * limit`` for the heat or the phase-field
        limit of :func:`stable_dt`; the limit itself is refused (its checkerboard is undamped).
    """
    if not dt > 0:
        raise ConfigError(f"dt must be > 0, got {dt}")
    limits = stable_dt(params, dx, laplacian)
    heat_formula = HEAT_LIMIT_FORMULA[laplacian]
    if isinstance(params, KarmaRappelParams):
        names = {
            "heat": f"explicit heat-equation limit {heat_formula.replace('k_max', 'D')} (f = "
            f"{karma_rappel.latent_heat_feedback(params):.4g}, the latent feedback "
            "lambda / (2 tau_min))",
            "phase_field": "explicit phase-field limit 2 tau_min / (rho_L W_max^2 "
            "+ 2 W_max W'_max / dx^2 + reaction decay rate)",
        }
        coefficients = f"D = {params.diffusivity:.6g}, tau_min = {params.tau_min:.6g}"
        hint = ""
    else:
        names = {
            "heat": f"explicit heat-equation limit {heat_formula} (f = "
            f"{latent_heat_feedback(params):.4g}, the latent heat's feedback K alpha gamma0 / "
            "(4 pi tau))",
            "phase_field": "explicit phase-field limit 2 tau / (rho_L eps_max^2 "
            "+ 2 eps_max eps'_max / dx^2 + (1 + alpha) / 2)",
        }
        coefficients = f"k_max = {params.conductivity_max:.6g}"
        hint = " or laplacian=9" if laplacian == 5 else ""
    for key in ("heat", "phase_field"):
        if dt >= (1.0 - 1e-9) * limits[key]:
            raise ConfigError(
                f"dt = {dt:.6g} is not below the {names[key]} = {limits[key]:.6g} "
                f"({laplacian}-point Laplacian, dx = {dx:.6g}, {coefficients}); take dt < "
                f"{limits[key]:.6g}" + (hint if key == "heat" else ""))


def check_laplacian(laplacian: int) -> None:
    if laplacian not in LAPLACIAN_RADIUS:
        raise ConfigError(f"laplacian must be 5 or 9, got {laplacian!r}")


@numba.njit(cache=True)
def fill_mirror_ghosts(f):
    """Zero-gradient ghosts: each ghost copies its interior neighbour (corners included)."""
    ny = f.shape[0] - 2
    nx = f.shape[1] - 2
    for i in range(1, nx + 1):
        f[0, i] = f[1, i]
        f[ny + 1, i] = f[ny, i]
    for j in range(0, ny + 2):
        f[j, 0] = f[j, 1]
        f[j, nx + 1] = f[j, nx]


@numba.njit(cache=True, inline="always")
def _div_flux(f, c, j, i, w_axis, w_diag):
    """``dx^2 div(c grad f)`` at (j, i): ``sum_n w_n (c_c + c_n) / 2 (f_n - f_c)``.

    Opposite neighbours are summed in pairs so that the result is bitwise invariant under the
    grid's reflections and its transpose (an exactly symmetric seed stays symmetric).
    """
    fc = f[j, i]
    cc = c[j, i]
    east_west = (cc + c[j, i + 1]) * (f[j, i + 1] - fc) + (cc + c[j, i - 1]) * (f[j, i - 1] - fc)
    north_south = (cc + c[j + 1, i]) * (f[j + 1, i] - fc) + (cc + c[j - 1, i]) * (f[j - 1, i] - fc)
    total = w_axis * (east_west + north_south)
    if w_diag != 0.0:
        ne_sw = (cc + c[j + 1, i + 1]) * (f[j + 1, i + 1] - fc) + (cc + c[j - 1, i - 1]) * (
            f[j - 1, i - 1] - fc
        )
        nw_se = (cc + c[j + 1, i - 1]) * (f[j + 1, i - 1] - fc) + (cc + c[j - 1, i + 1]) * (
            f[j - 1, i + 1] - fc
        )
        total += w_diag * (ne_sw + nw_se)
    return 0.5 * total


@numba.njit(cache=True, parallel=True)
def _coefficients(
    psi, dx, eps_bar, delta, mode, theta0, conductivity_liquid, conductivity_solid,
    eps2, flux_a, flux_b, heat_coefficient,
):  # fmt: skip
    """Cell coefficients of Eq. 29 (``eps^2``, ``a = eps eps' psi_y``, ``b = eps eps' psi_x``)
    and of the heat equation (``k``, Eq. 32), with their ghosts."""
    ny = psi.shape[0] - 2
    nx = psi.shape[1] - 2
    inv_2dx = 0.5 / dx
    for j in prange(1, ny + 1):
        for i in range(1, nx + 1):
            psi_x = (psi[j, i + 1] - psi[j, i - 1]) * inv_2dx
            psi_y = (psi[j + 1, i] - psi[j - 1, i]) * inv_2dx
            theta = math.atan2(psi_y, psi_x)  # Eq. 27 with the quadrant (note 6)
            eps, deps_dtheta = anisotropy(theta, eps_bar, delta, mode, theta0)
            eps2[j, i] = eps * eps
            flux_a[j, i] = eps * deps_dtheta * psi_y
            flux_b[j, i] = eps * deps_dtheta * psi_x
    for j in prange(0, ny + 2):
        for i in range(0, nx + 2):
            heat_coefficient[j, i] = conductivity(
                psi[j, i], conductivity_liquid, conductivity_solid
            )
    # eps^2 only weighs face differences, which vanish across a mirrored face: copy it.
    fill_mirror_ghosts(eps2)
    # The cross fluxes are averaged onto the wall face by the central difference; odd ghosts
    # make that face value zero (zero flux through the wall).
    for j in range(1, ny + 1):
        flux_a[j, 0] = -flux_a[j, 1]
        flux_a[j, nx + 1] = -flux_a[j, nx]
    for i in range(1, nx + 1):
        flux_b[0, i] = -flux_b[1, i]
        flux_b[ny + 1, i] = -flux_b[ny, i]


@numba.njit(cache=True, parallel=True)
def _euler_update(
    psi, T, eps2, flux_a, flux_b, heat_coefficient, dx, dt, tau, alpha, gamma0, T_eq,
    latent_heat, w_axis, w_diag, psi_new, T_new,
):  # fmt: skip
    """One explicit Euler step of Eq. 29 and the heat equation into ``psi_new``, ``T_new``."""
    ny = psi.shape[0] - 2
    nx = psi.shape[1] - 2
    inv_dx2 = 1.0 / (dx * dx)
    inv_2dx = 0.5 / dx
    for j in prange(1, ny + 1):
        for i in range(1, nx + 1):
            diffusion = _div_flux(psi, eps2, j, i, w_axis, w_diag) * inv_dx2
            cross = (
                -(flux_a[j, i + 1] - flux_a[j, i - 1]) + (flux_b[j + 1, i] - flux_b[j - 1, i])
            ) * inv_2dx
            dpsi = phase_field_increment(
                diffusion, cross, psi[j, i], T[j, i], dt, tau, alpha, gamma0, T_eq
            )
            psi_new[j, i] = psi[j, i] + dpsi
            heat_diffusion = _div_flux(T, heat_coefficient, j, i, w_axis, w_diag) * inv_dx2
            T_new[j, i] = T[j, i] + temperature_increment(heat_diffusion, dpsi, dt, latent_heat)
    fill_mirror_ghosts(psi_new)
    fill_mirror_ghosts(T_new)


@numba.njit(cache=True, parallel=True)
def _euler_update_karma_rappel(
    phi, U, W2, flux_a, flux_b, dx, dt, tau0, W0, coupling, diffusivity, w_axis, w_diag,
    phi_new, U_new, unit,
):  # fmt: skip
    """One explicit Euler step of (KR3) and (KR4) into ``phi_new``, ``U_new``: the spatial
    operators of :func:`_euler_update` (``W2`` in place of ``eps^2``; ``unit``, all ones,
    makes ``_div_flux`` the plain Laplacian of U)."""
    ny = phi.shape[0] - 2
    nx = phi.shape[1] - 2
    inv_dx2 = 1.0 / (dx * dx)
    inv_2dx = 0.5 / dx
    for j in prange(1, ny + 1):
        for i in range(1, nx + 1):
            diffusion = _div_flux(phi, W2, j, i, w_axis, w_diag) * inv_dx2
            cross = (
                -(flux_a[j, i + 1] - flux_a[j, i - 1]) + (flux_b[j + 1, i] - flux_b[j - 1, i])
            ) * inv_2dx
            dphi = karma_rappel.phase_field_increment(
                diffusion, cross, phi[j, i], U[j, i], W2[j, i], dt, tau0, W0, coupling
            )
            phi_new[j, i] = phi[j, i] + dphi
            lap_U = _div_flux(U, unit, j, i, w_axis, w_diag) * inv_dx2
            U_new[j, i] = U[j, i] + karma_rappel.temperature_increment(lap_U, dphi, dt,
                                                                       diffusivity)
    fill_mirror_ghosts(phi_new)
    fill_mirror_ghosts(U_new)


def step(state: State, params, dx: float, dt: float, laplacian: int) -> None:
    """Advance ``state`` by one explicit Euler step (in place; swaps the field buffers), by
    the update of the parameters' model (:data:`MODEL_STEPS`).

    No stability check here: :func:`sphpf.solvers.fd_loop.run_fd` checks dt once with
    :func:`check_dt`.
    """
    MODEL_STEPS[params.name](state, params, dx, dt, laplacian)
    state.psi, state.psi_new = state.psi_new, state.psi
    state.T, state.T_new = state.T_new, state.T
    state.step += 1
    state.t = state.step * dt


def _step_kobayashi(state: State, params: KobayashiParams, dx: float, dt: float,
                    laplacian: int) -> None:
    _coefficients(
        state.psi, float(dx), float(params.eps_bar), float(params.delta), float(params.mode),
        float(params.theta0), float(params.conductivity_liquid), float(params.conductivity_solid),
        state.eps2, state.flux_a, state.flux_b, state.heat_coefficient,
    )  # fmt: skip
    w_axis, w_diag = LAPLACIAN_WEIGHTS[laplacian]
    _euler_update(
        state.psi, state.T, state.eps2, state.flux_a, state.flux_b, state.heat_coefficient,
        float(dx), float(dt), float(params.tau), float(params.alpha), float(params.gamma0),
        T_EQ, float(params.latent_heat), w_axis, w_diag, state.psi_new, state.T_new,
    )  # fmt: skip


def _step_karma_rappel(state: State, params: KarmaRappelParams, dx: float, dt: float,
                       laplacian: int) -> None:
    # W(n) is Kobayashi's eps with eps_bar = W0, delta = eps4 (KR1); the heat coefficient
    # array (conductivities 1) is the all-ones coefficient of the plain Laplacian of U.
    _coefficients(
        state.psi, float(dx), float(params.W0), float(params.eps4), float(params.mode),
        float(params.theta0), 1.0, 1.0, state.eps2, state.flux_a, state.flux_b,
        state.heat_coefficient,
    )  # fmt: skip
    w_axis, w_diag = LAPLACIAN_WEIGHTS[laplacian]
    _euler_update_karma_rappel(
        state.psi, state.T, state.eps2, state.flux_a, state.flux_b, float(dx), float(dt),
        float(params.tau0), float(params.W0), float(params.coupling), float(params.diffusivity),
        w_axis, w_diag, state.psi_new, state.T_new, state.heat_coefficient,
    )  # fmt: skip


#: The update of each model, by its name (``params.name``, :data:`sphpf.models.MODELS`).
MODEL_STEPS = {"kobayashi": _step_kobayashi, "karma_rappel": _step_karma_rappel}
