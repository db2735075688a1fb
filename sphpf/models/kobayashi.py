"""Kobayashi's (1993) phase-field model of a pure undercooled melt (paper section 2.1).

Equations (paper numbering; the typos of the printed paper are in DESIGN.md notes 1, 4 and 6):

- driving force, Eq. 25:  ``m(T) = (alpha / pi) atan(gamma0 (T_eq - T))``
- anisotropy, Eq. 26:     ``eps = eps_bar (1 + delta cos(mode (theta - theta0)))``,
  ``deps/dtheta = -eps_bar delta mode sin(mode (theta - theta0))``
- growth angle, Eq. 27:   ``theta = atan2(dpsi/dy, dpsi/dx)`` (the printed atan loses the
  quadrant, note 6)
- phase field, Eq. 29:
  ``tau dpsi/dt = div(eps^2 grad psi) - d/dx(eps eps' dpsi/dy) + d/dy(eps eps' dpsi/dx)
  + psi (1 - psi) (psi - 1/2 + m)``
- heat, Eqs. 31-32 in Kobayashi's reading (note 1):
  ``dT/dt = div(k grad T) + latent_heat dpsi/dt``, ``k = k_l (1 - psi) + k_s psi``

In 3D (the FD grid, :mod:`sphpf.solvers.fd3d`; the lattice particles,
:mod:`sphpf.solvers.sph_pfm3d`) the anisotropy is cubic, the paper's Eq. 26
with mode 4 on the sphere of normals ``n = grad psi / |grad psi|``:
``eps(n) = eps_bar (1 - 3 delta + 4 delta (nx^4 + ny^4 + nz^4))`` in the crystal's frame
(turned by ``theta0`` about z); for ``nz = 0``, ``nx^4 + ny^4 = (3 + cos 4 theta) / 4``
makes it exactly the 2D ``eps_bar (1 + delta cos 4 theta)``. Eq. 29 is then written in its
divergence form ``tau dpsi/dt = div(eps^2 grad psi + |grad psi|^2 eps deps/d(grad psi))
+ psi (1 - psi) (psi - 1/2 + m)``, whose second flux is, for ``nz = 0``, the 2D cross
terms' ``eps eps' (-psi_y, psi_x)``: the flux of Karma and Rappel's (KR3) with ``W -> eps``
(:func:`sphpf.models.karma_rappel.cubic_anisotropy` at ``W0 = eps_bar``,
``eps4 = delta``); tau and the heat equation are the 2D ones.

Symbols and parameter names (name: paper symbol, meaning):

- ``tau``: tau, relaxation time on the left of Eq. 29
- ``eps_bar``: d_0, mean gradient-energy coefficient (sets the interface width), Eq. 26
- ``delta``: A (delta in section 4.3), anisotropy strength, Eq. 26
- ``mode``: beta (Kobayashi's j), anisotropy mode = number of preferred directions, Eq. 26
- ``theta0``: theta_0, preferred orientation to the x axis, Eq. 26; radians in the library
- ``alpha``: alpha, driving-force amplitude, Eq. 25 (``alpha < 1`` keeps ``|m| < 1/2``)
- ``gamma0``: gamma_o, driving-force steepness, Eq. 25
- ``latent_heat``: Kobayashi's K, dimensionless latent heat, the source of Eq. 31 (note 1)
- ``conductivity_liquid``, ``conductivity_solid``: K_l, K_s of Eq. 32 (default 1)
- ``undercooling``: Delta, ``T_eq - T_melt``; the melt starts at ``T = T_EQ - undercooling``

Temperature convention (Kobayashi's): ``T_EQ = 1`` and the melt starts at ``T = 0``, i.e.
``undercooling = 1``; the seed starts at the melt temperature too.

Heat reading: the paper calls K a "thermal conductivity" that multiplies ``lap T`` (Eq. 31)
with a latent heat L; Kobayashi's model, whose dendrites the paper reproduces, has diffusivity 1
and K as the latent heat. Both are this one equation: Kobayashi's reading is the default
(``latent_heat = 1.8``, conductivities 1); the literal reading is
:func:`literal_heat_reading` (``latent_heat = 1``, conductivities 1.8). See
``benchmarks/results/fd_study.md`` for which one grows a dendrite.

The pointwise functions are ``numba.njit(inline='always')``: a solver's kernel inlines them.
Numba's on-disk cache tracks only the caller's source file, so after editing this module clear
the ``__pycache__`` of the solvers that inline it (``*.nbi``, ``*.nbc``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import ClassVar

import numba

from sphpf import ConfigError
from sphpf.models.karma_rappel import CUBIC_FLUX_FACTOR

#: Fields the model evolves: phase field (1 solid, 0 liquid) and temperature.
FIELDS = ("psi", "T")

#: Equilibrium (melting) temperature of Kobayashi's scaling, Eq. 25's ``T_eq``.
T_EQ = 1.0


@dataclass(frozen=True)
class KobayashiParams:
    """Parameters of Kobayashi's model, defaults from the paper's section 4.3.

    See the module docstring for the symbol of each field and its equation. ``theta0`` is in
    radians. Note: for ``delta >= 1 / (mode^2 - 1)`` the interface stiffness
    ``eps (eps + eps'')`` turns negative in some directions (corners form and the continuous
    problem is ill-posed there); the paper runs such cases (mode 10 with delta 0.02), so it is
    allowed.
    """

    name: ClassVar[str] = "kobayashi"  # the registry name (sphpf.models.MODELS)

    tau: float = 0.0003
    eps_bar: float = 0.01
    delta: float = 0.02
    mode: int = 4
    theta0: float = 0.0
    alpha: float = 0.9
    gamma0: float = 10.0
    latent_heat: float = 1.8
    conductivity_liquid: float = 1.0
    conductivity_solid: float = 1.0
    undercooling: float = 1.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ConfigError(f"KobayashiParams.{f.name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ConfigError(f"KobayashiParams.{f.name} must be finite, got {value!r}")
        positive = ("tau", "eps_bar", "conductivity_liquid", "conductivity_solid")
        for name in positive:
            if getattr(self, name) <= 0:
                raise ConfigError(f"KobayashiParams.{name} must be > 0, got {getattr(self, name)}")
        for name in ("gamma0", "latent_heat"):
            if getattr(self, name) < 0:
                raise ConfigError(f"KobayashiParams.{name} must be >= 0, got {getattr(self, name)}")
        if not 0 <= self.delta < 1:
            raise ConfigError(f"KobayashiParams.delta must be in [0, 1), got {self.delta}")
        if int(self.mode) != self.mode or self.mode < 1:
            raise ConfigError(f"KobayashiParams.mode must be an integer >= 1, got {self.mode}")
        # |m| < alpha / 2 must stay below 1/2, or a well of the potential (Eq. 24) disappears.
        if not 0 <= self.alpha < 1:
            raise ConfigError(f"KobayashiParams.alpha must be in [0, 1), got {self.alpha}")

    @property
    def T_melt(self) -> float:
        """Initial melt temperature ``T_EQ - undercooling`` (0 for the defaults)."""
        return T_EQ - self.undercooling

    @property
    def eps_max(self) -> float:
        """Largest ``eps`` over angles, ``eps_bar (1 + delta)`` (Eq. 26)."""
        return self.eps_bar * (1.0 + self.delta)

    @property
    def deps_max(self) -> float:
        """Largest ``|deps/dtheta|`` over angles, ``eps_bar delta mode`` (Eq. 26)."""
        return self.eps_bar * self.delta * self.mode

    @property
    def conductivity_max(self) -> float:
        """Largest heat coefficient of Eq. 32 over ``0 <= psi <= 1``."""
        return max(self.conductivity_liquid, self.conductivity_solid)


def literal_heat_reading(params: KobayashiParams) -> KobayashiParams:
    """The paper's Eq. 31 read literally: K multiplies ``lap T`` and the latent heat is 1.

    ``dT/dt = K lap T + 1 * dpsi/dt`` with ``K = params.latent_heat``: the same equation as
    Kobayashi's with ``latent_heat = 1`` and both conductivities equal to K (DESIGN note 1).
    """
    return replace(
        params,
        latent_heat=1.0,
        conductivity_liquid=params.latent_heat,
        conductivity_solid=params.latent_heat,
    )


# --- pointwise right-hand-side pieces (inlined into solver kernels) --------------------------


@numba.njit(cache=True, inline="always")
def driving_force(T, alpha, gamma0, T_eq):
    """Driving force of interface motion, Eq. 25: ``(alpha / pi) atan(gamma0 (T_eq - T))``."""
    return alpha / math.pi * math.atan(gamma0 * (T_eq - T))


@numba.njit(cache=True, inline="always")
def anisotropy(theta, eps_bar, delta, mode, theta0):
    """Gradient-energy coefficient and its angle derivative, Eq. 26 (DESIGN note 6).

    Returns ``(eps, deps_dtheta)`` with ``eps = eps_bar (1 + delta cos(mode (theta - theta0)))``
    and ``deps_dtheta = -eps_bar delta mode sin(mode (theta - theta0))``; ``theta`` is
    ``atan2(psi_y, psi_x)``.
    """
    phase = mode * (theta - theta0)
    eps = eps_bar * (1.0 + delta * math.cos(phase))
    deps_dtheta = -eps_bar * delta * mode * math.sin(phase)
    return eps, deps_dtheta


@numba.njit(cache=True, inline="always")
def anisotropy_of_gradient(gx, gy, eps_bar, delta, mode, cos0, sin0):
    """Eq. 26 at ``theta = atan2(gy, gx)`` (Eq. 27) without a transcendental function.

    ``cos(mode (theta - theta0))`` and its sine are the real and imaginary parts of
    ``(u e^{-i theta0})^mode = u^mode e^{-i mode theta0}`` with ``u = (gx + i gy) / |g|``:
    ``mode`` complex products and ``(cos0, sin0) = (cos, sin)(mode theta0)``, computed once
    per particle (atan2, cos and sin cost a quarter of the particle step). ``mode`` is an
    int; a zero gradient takes ``theta = 0`` as ``atan2(0, 0)`` does. Same returns as
    :func:`anisotropy`.
    """
    norm = math.sqrt(gx * gx + gy * gy)
    c, s = (gx / norm, gy / norm) if norm > 0.0 else (1.0, 0.0)
    cm, sm = 1.0, 0.0
    for _ in range(mode):
        cm, sm = cm * c - sm * s, cm * s + sm * c
    cos_phase = cm * cos0 + sm * sin0
    sin_phase = sm * cos0 - cm * sin0
    eps = eps_bar * (1.0 + delta * cos_phase)
    deps_dtheta = -eps_bar * delta * mode * sin_phase
    return eps, deps_dtheta


@numba.njit(cache=True, inline="always")
def reaction(psi, m):
    """Double-well term of Eq. 29, ``psi (1 - psi) (psi - 1/2 + m)`` (= -df/dpsi of Eq. 24)."""
    return psi * (1.0 - psi) * (psi - 0.5 + m)


@numba.njit(cache=True, inline="always")
def conductivity(psi, conductivity_liquid, conductivity_solid):
    """Phase-weighted heat coefficient, Eq. 32: ``k_l (1 - psi) + k_s psi``.

    Written as ``k_l + (k_s - k_l) psi`` so that equal conductivities give exactly ``k_l``.
    """
    return conductivity_liquid + (conductivity_solid - conductivity_liquid) * psi


@numba.njit(cache=True, inline="always")
def phase_field_increment(diffusion, anisotropic_cross, psi, T, dt, tau, alpha, gamma0, T_eq):
    """Explicit Euler increment of Eq. 29 at one point.

    ``diffusion`` is the solver's ``div(eps^2 grad psi)`` and ``anisotropic_cross`` its
    ``-d/dx(eps eps' psi_y) + d/dy(eps eps' psi_x)``; the 1/tau applies to the whole
    right-hand side (DESIGN note 4).
    """
    m = driving_force(T, alpha, gamma0, T_eq)
    return dt / tau * (diffusion + anisotropic_cross + reaction(psi, m))


@numba.njit(cache=True, inline="always")
def temperature_increment(heat_diffusion, dpsi, dt, latent_heat):
    """Explicit Euler increment of the heat equation (Eq. 31, Kobayashi's reading, note 1).

    ``heat_diffusion`` is the solver's ``div(k grad T)``; the latent source is
    ``latent_heat (psi^{n+1} - psi^n)``, with no division by dt (DESIGN note 4).
    """
    return dt * heat_diffusion + latent_heat * dpsi


# --- stable time step -------------------------------------------------------------------------


def latent_heat_feedback(params: KobayashiParams) -> float:
    """Largest rate at which the latent heat feeds a temperature error back on itself.

    At an interface point one explicit step gives ``dT^{n+1}/dT^n = 1 - dt rho k
    - K (dt / tau) psi (1 - psi) |m'(T)|`` with ``psi (1 - psi) <= 1/4`` and
    ``|m'| <= alpha gamma0 / pi`` (Eq. 25): the rate ``K alpha gamma0 / (4 pi tau)`` adds to
    the heat operator's spectral radius. Without it the heat step near its plain limit
    ``2 / (rho k)`` leaves the checkerboard barely damped at the interface and the growth goes
    wrong without a blow-up (at dx = 0.02 the 9-point FD tip at t = 0.2 is 2.30 at dt =
    1.35e-4 against 1.96 at the paper's 1e-4).
    """
    return params.latent_heat * params.alpha * params.gamma0 / (4.0 * math.pi * params.tau)


def explicit_dt_limits(
    params: KobayashiParams, laplacian_radius: float, gradient_radius: float
) -> dict[str, float]:
    """Explicit Euler stable time steps of the heat equation and of Eq. 29.

    Forward Euler is stable while ``dt * rho <= 2`` for the spectral radius ``rho`` of the
    (negative semi-definite) operator. The solver supplies its discrete operators' radii.

    Parameters
    ----------
    params
        Model parameters.
    laplacian_radius
        Largest ``|eigenvalue|`` of the solver's discrete Laplacian (1/length^2), e.g.
        ``8 / dx^2`` for the 5-point stencil. For variable coefficients ``c <= c_max`` the
        operator ``div(c grad)`` in the ``(c_i + c_j) / 2`` form is bounded by
        ``c_max`` times it.
    gradient_radius
        Largest ``|eigenvalue|`` of one discrete first derivative (1/length), e.g. ``1 / dx``
        for central differences; it bounds the anisotropic cross terms of Eq. 29.

    Returns
    -------
    dict
        ``heat``: ``2 / (laplacian_radius k_max + f)`` with ``f`` the latent heat's
        feedback (:func:`latent_heat_feedback`; exact for constant k and no latent heat);
        ``phase_field``: ``2 tau / (laplacian_radius eps_max^2
        + 2 eps_max eps'_max gradient_radius^2 + (1 + alpha) / 2)``, a Gershgorin-style bound
        with the coefficients frozen (the reaction's decay rate is at most ``1/2 + |m|``).
    """
    heat = 2.0 / (laplacian_radius * params.conductivity_max + latent_heat_feedback(params))
    rate = (
        laplacian_radius * params.eps_max**2
        + 2.0 * params.eps_max * params.deps_max * gradient_radius**2
        + 0.5 * (1.0 + params.alpha)
    )
    phase_field = 2.0 * params.tau / rate
    return {"heat": heat, "phase_field": phase_field}


def explicit_dt_limits_cubic(params: KobayashiParams, laplacian_radius: float,
                             gradient_radius: float) -> dict[str, float]:
    """:func:`explicit_dt_limits` of the 3D cubic form (module docstring): the same rates
    with ``eps'_max`` the cubic flux's bound ``4.5 delta eps_bar``
    (:data:`sphpf.models.karma_rappel.CUBIC_FLUX_FACTOR`: ``|A| <= 4.5 delta eps_bar eps
    |grad psi|``, ``mode delta eps_bar = 4 delta eps_bar`` in 2D); ``eps_max`` is
    ``eps_bar (1 + delta)`` (along <100>) in both, tau constant. ``feedback``: ``2 / f``, the
    latent heat's coupling alone (as :func:`sphpf.solvers.sph_pfm.step_bounds` in 2D and
    Karma-Rappel's cubic limits), which the 3D particles' and band's schedules read."""
    feedback = latent_heat_feedback(params)
    heat = 2.0 / (laplacian_radius * params.conductivity_max + feedback)
    rate = (laplacian_radius * params.eps_max**2
            + 2.0 * params.eps_max * CUBIC_FLUX_FACTOR * params.delta * params.eps_bar
            * gradient_radius**2
            + 0.5 * (1.0 + params.alpha))
    return {"heat": heat, "phase_field": 2.0 * params.tau / rate,
            "feedback": 2.0 / feedback if feedback > 0 else math.inf}
