"""Karma and Rappel's (1998) quantitative phase-field model of a pure undercooled melt, in the
form of PFHub benchmark 3 (usnistgov/pfhub, ``benchmarks/benchmark3.ipynb``).

Equations (numbered here; PFHub's notation):

- (KR1) anisotropy: ``a(n) = 1 + eps4 cos(mode (theta - theta0))``, ``theta = atan2(phi_y,
  phi_x)``; ``W(n) = W0 a(n)``, ``tau(n) = tau0 a(n)^2``
- (KR2) coupling: ``lambda = D tau0 / (0.6267 W0^2)`` (the thin-interface choice with
  vanishing interface kinetics)
- (KR3) phase field, ``phi`` in [-1, 1], solid +1:
  ``tau(n) dphi/dt = [phi - lambda U (1 - phi^2)] (1 - phi^2) + div(W^2 grad phi)
  + d/dx(|grad phi|^2 W dW/dphi_x) + d/dy(|grad phi|^2 W dW/dphi_y)``
- (KR4) heat, ``U = (T - T_m) / (L / c_p)``: ``dU/dt = D lap U + 1/2 dphi/dt``
- (KR5) free energy: ``F = int [W^2 |grad phi|^2 / 2 + f_chem] dV`` with
  ``f_chem = -phi^2/2 + phi^4/4 + lambda U phi (1 - 2 phi^2/3 + phi^4/5)``

In 2D the two derivative terms of (KR3) are Kobayashi's cross terms: with ``W' = dW/dtheta``,
``|grad phi|^2 dW/dphi_x = -W' phi_y`` and ``|grad phi|^2 dW/dphi_y = W' phi_x``, so they
read ``-d/dx(W W' phi_y) + d/dy(W W' phi_x)``, and ``W`` is Kobayashi's ``eps`` (Eq. 26)
with ``eps_bar = W0``, ``delta = eps4``. The solvers therefore compute the same coefficients
(``W^2``, ``a = W W' phi_y``, ``b = W W' phi_x``) for both models; what differs is pointwise:
``tau(n) = tau0 W^2 / W0^2`` (from the stored ``W^2``), the reaction, the heat equation's
diffusivity and latent factor 1/2, and the admissible range of phi.

Symbols and parameter names: ``W0`` (interface width), ``tau0`` (relaxation time), ``eps4``
(anisotropy strength eps_m), ``mode`` (symmetry order m), ``theta0`` (offset angle, radians
in the library, degrees in the config), ``diffusivity`` (D), ``undercooling`` (PFHub's
Delta: the initial ``U`` everywhere, negative below melting).

The pointwise functions are ``numba.njit(inline='always')``: after editing them clear the
solvers' ``__pycache__`` (``*.nbi``, ``*.nbc``), as for :mod:`sphpf.models.kobayashi`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import ClassVar

import numba
import numpy as np

from sphpf import ConfigError

#: Fields the model evolves: phase field (+1 solid, -1 liquid) and reduced temperature.
FIELDS = ("phi", "U")

#: The factor of dphi/dt in (KR4): the latent heat released per unit change of phi.
LATENT_FACTOR = 0.5

#: (KR2)'s constant: Karma & Rappel's a_2 of the thin-interface analysis (zero kinetics).
THIN_INTERFACE_CONSTANT = 0.6267

#: Karma & Rappel's a_1 of the thin-interface analysis: the capillary length is
#: ``d0 = a_1 W0 / lambda`` (KR 1998, with a_1 = 5 sqrt(2) / 8).
CAPILLARY_CONSTANT = 0.8839

#: The blow-up guard's admissible range of phi (the wells are at +-1).
PHI_RANGE = (-1.1, 1.1)

#: The 10-90 % width (of (phi + 1) / 2) of the planar equilibrium profile
#: phi = tanh(x / (sqrt 2 W0)), in units of W0: 2 sqrt(2) atanh(0.8) = 3.107 (the narrow
#: band measures its half width in these, as Kobayashi's in 6.21 eps_bar)
WIDTH_PER_W0 = 2.0 * math.sqrt(2.0) * math.atanh(0.8)


@dataclass(frozen=True)
class KarmaRappelParams:
    """Parameters of (KR1)-(KR4), defaults PFHub benchmark 3's table.

    ``eps4 < 1 / (mode^2 - 1)`` (1/15 for mode 4) keeps the interface stiffness
    ``W + W''`` positive in every direction (no corners); larger values are refused, since
    the model as posed has no regularization for them.
    """

    name: ClassVar[str] = "karma_rappel"

    W0: float = 1.0
    tau0: float = 1.0
    eps4: float = 0.05
    mode: int = 4
    theta0: float = 0.0
    diffusivity: float = 10.0
    undercooling: float = -0.3

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ConfigError(f"KarmaRappelParams.{f.name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ConfigError(f"KarmaRappelParams.{f.name} must be finite, got {value!r}")
        for key in ("W0", "tau0", "diffusivity"):
            if getattr(self, key) <= 0:
                raise ConfigError(f"KarmaRappelParams.{key} must be > 0, got "
                                  f"{getattr(self, key)}")
        if int(self.mode) != self.mode or self.mode < 1:
            raise ConfigError(f"KarmaRappelParams.mode must be an integer >= 1, got {self.mode}")
        limit = 1.0 / (self.mode**2 - 1) if self.mode > 1 else 1.0
        if not 0 <= self.eps4 < limit:
            raise ConfigError(f"KarmaRappelParams.eps4 must be in [0, {limit:.4g}) for mode "
                              f"{self.mode} (positive stiffness W + W''), got {self.eps4}")
        # |U| < 1: beyond -1 the melt is hypercooled (the latent heat cannot bring the
        # interface to melting) and (KR2)'s thin-interface calibration does not apply.
        if not -1.0 < self.undercooling < 1.0:
            raise ConfigError(f"KarmaRappelParams.undercooling must be in (-1, 1), got "
                              f"{self.undercooling}")

    @property
    def coupling(self) -> float:
        """lambda of (KR2), ``D tau0 / (0.6267 W0^2)`` (15.96 for the defaults)."""
        return self.diffusivity * self.tau0 / (THIN_INTERFACE_CONSTANT * self.W0**2)

    @property
    def capillary_length(self) -> float:
        """d0 of the sharp-interface limit, ``a_1 W0 / lambda`` (0.2770 W0 at D = 2)."""
        return CAPILLARY_CONSTANT * self.W0 / self.coupling

    @property
    def interface_width(self) -> float:
        """The 10-90 % width of the equilibrium profile, ``WIDTH_PER_W0 W0`` (3.107 W0)."""
        return WIDTH_PER_W0 * self.W0

    @property
    def W_max(self) -> float:
        """Largest ``W`` over angles, ``W0 (1 + eps4)`` (KR1)."""
        return self.W0 * (1.0 + self.eps4)

    @property
    def dW_max(self) -> float:
        """Largest ``|dW/dtheta|`` over angles, ``W0 eps4 mode`` (KR1)."""
        return self.W0 * self.eps4 * self.mode

    @property
    def tau_min(self) -> float:
        """Smallest ``tau(n)``, ``tau0 (1 - eps4)^2`` (KR1): the fastest relaxation."""
        return self.tau0 * (1.0 - self.eps4) ** 2


# --- pointwise right-hand-side pieces (inlined into solver kernels) --------------------------


@numba.njit(cache=True, inline="always")
def reaction(phi, U, coupling):
    """The first term of (KR3), ``[phi - lambda U (1 - phi^2)] (1 - phi^2)`` (= -df_chem/dphi
    of (KR5))."""
    g = 1.0 - phi * phi
    return (phi - coupling * U * g) * g


@numba.njit(cache=True, inline="always")
def phase_field_increment(diffusion, anisotropic_cross, phi, U, W2, dt, tau0, W0, coupling):
    """Explicit Euler increment of (KR3) at one point.

    ``diffusion`` is the solver's ``div(W^2 grad phi)``, ``anisotropic_cross`` its
    ``-d/dx(W W' phi_y) + d/dy(W W' phi_x)`` (the 2D form of the derivative terms), ``W2``
    the point's ``W^2``: ``tau(n) = tau0 a^2 = tau0 W^2 / W0^2`` (KR1).
    """
    tau = tau0 * W2 / (W0 * W0)
    return dt / tau * (diffusion + anisotropic_cross + reaction(phi, U, coupling))


@numba.njit(cache=True, inline="always")
def temperature_increment(laplacian_U, dphi, dt, diffusivity):
    """Explicit Euler increment of (KR4): ``dt D lap U + (phi^{n+1} - phi^n) / 2``."""
    return dt * diffusivity * laplacian_U + LATENT_FACTOR * dphi


# --- free energy (KR5) ------------------------------------------------------------------------


def chemical_energy(phi, U, coupling):
    """``f_chem`` of (KR5) (arrays or scalars)."""
    phi2 = phi * phi
    return -0.5 * phi2 + 0.25 * phi2 * phi2 + coupling * U * phi * (
        1.0 - 2.0 / 3.0 * phi2 + 0.2 * phi2 * phi2)


def anisotropy_of_angle(theta, params: KarmaRappelParams):
    """``W(n)`` and ``dW/dtheta`` of (KR1) at ``theta`` (arrays or scalars)."""
    phase = params.mode * (np.asarray(theta) - params.theta0)
    W = params.W0 * (1.0 + params.eps4 * np.cos(phase))
    return W, -params.W0 * params.eps4 * params.mode * np.sin(phase)


def free_energy_density(phi, U, phi_x, phi_y, params: KarmaRappelParams):
    """The integrand of (KR5), ``W(n)^2 |grad phi|^2 / 2 + f_chem``, from phi, U and the
    gradient of phi (arrays); ``theta = atan2(phi_y, phi_x)`` (0 where the gradient is 0,
    where the gradient term vanishes anyway)."""
    W, _ = anisotropy_of_angle(np.arctan2(phi_y, phi_x), params)
    return 0.5 * W**2 * (phi_x**2 + phi_y**2) + chemical_energy(phi, U, params.coupling)


# --- stable time step -------------------------------------------------------------------------


def latent_heat_feedback(params: KarmaRappelParams) -> float:
    """Largest rate at which the latent heat feeds a U error back on itself.

    One explicit step at an interface point gives ``dU^{n+1}/dU^n = 1 - dt rho D
    - (1/2)(dt / tau) lambda (1 - phi^2)^2`` (KR3-KR4): the rate ``lambda / (2 tau_min)``
    adds to the heat operator's spectral radius (8.84 for the defaults)."""
    return LATENT_FACTOR * params.coupling / params.tau_min


def reaction_decay_rate(params: KarmaRappelParams) -> float:
    """Largest ``-d(reaction)/dphi`` over phi in [-1, 1] and ``|U| <= |undercooling|``.

    ``-d/dphi [(phi - lambda U g) g] = 3 phi^2 - 1 - 4 lambda U phi g`` with ``g = 1 - phi^2``;
    with ``c = 4 lambda |U|`` its maximum is that of ``h = 3 phi^2 - 1 + c phi (1 - phi^2)``
    on [0, 1]: ``h(1) = 2``, or the root of ``h' = 6 phi + c (1 - 3 phi^2)``,
    ``phi* = (6 + sqrt(36 + 12 c^2)) / (6 c)``, where it lies in [0, 1]. U stays between its
    initial value and melting (0) in the growth problem, so ``|U| <= |undercooling|``
    (7.40 for the defaults).
    """
    c = 4.0 * params.coupling * abs(params.undercooling)
    best = 2.0
    if c > 0.0:
        root = (6.0 + math.sqrt(36.0 + 12.0 * c * c)) / (6.0 * c)
        if root <= 1.0:
            best = max(best, 3.0 * root**2 - 1.0 + c * root * (1.0 - root**2))
    return best


def explicit_dt_limits(
    params: KarmaRappelParams, laplacian_radius: float, gradient_radius: float
) -> dict[str, float]:
    """Explicit Euler stable time steps of (KR4) and (KR3).

    Forward Euler is stable while ``dt * rate <= 2`` for the operator's largest decay rate.

    Parameters
    ----------
    laplacian_radius
        Largest ``|eigenvalue|`` of the solver's discrete Laplacian (1/length^2).
    gradient_radius
        Largest ``|eigenvalue|`` of one discrete first derivative (1/length); it bounds the
        anisotropic cross terms.

    Returns
    -------
    dict
        ``heat``: ``2 / (laplacian_radius D + f)``, ``f`` the latent feedback
        (:func:`latent_heat_feedback`); ``phase_field``: ``2 tau_min / (laplacian_radius
        W_max^2 + 2 W_max W'_max gradient_radius^2 + r)`` with ``r``
        :func:`reaction_decay_rate`: the coefficients frozen, the smallest ``tau(n)``
        (``tau0 (1 - eps4)^2``) dividing the largest rates; ``feedback``: ``2 / f``, the
        latent coupling's own limit per phase-field step when the heat is sub-cycled.
    """
    feedback = latent_heat_feedback(params)
    heat = 2.0 / (laplacian_radius * params.diffusivity + feedback)
    rate = (laplacian_radius * params.W_max**2
            + 2.0 * params.W_max * params.dW_max * gradient_radius**2
            + reaction_decay_rate(params))
    return {"heat": heat, "phase_field": 2.0 * params.tau_min / rate,
            "feedback": 2.0 / feedback}


# --- three dimensions: the cubic anisotropy in the flux form of (KR3) -------------------------
#
# (KR1c) ``a(n) = 1 - 3 eps4 + 4 eps4 (n_x^4 + n_y^4 + n_z^4)`` (Karma & Rappel 1996 and
# 1998, their 3D form), n in the crystal's frame. In the plane n_z = 0 it is (KR1) with
# mode 4: n_x^4 + n_y^4 = (3 + cos 4 theta) / 4. The derivative terms of (KR3) are the divergence of
# ``A = |grad phi|^2 W dW/d(grad phi)``; with p = grad phi, q = |p|^2 and S = sum p_i^4,
# ``A_j = 16 eps4 W0 W (p_j^3 - p_j S / q) / q`` (in 2D: -W W' phi_y, W W' phi_x).

#: Extremes of (KR1c): ``a`` is largest along <100> (1 + eps4), smallest along <111>
#: (1 - 5 eps4 / 3), and 1 - eps4 along <110>.
CUBIC_A_MIN_FACTOR = 5.0 / 3.0

#: ``max |A| / (eps4 W0 W |grad phi|)`` over directions: 16 max |n^3 - n sum n_i^4| = 4.49
#: (sampled on the sphere; 4 in a plane, the 2D ``W'_max / (eps4 W0)``), rounded up.
CUBIC_FLUX_FACTOR = 4.5


@numba.njit(cache=True, inline="always")
def cubic_anisotropy(p0, p1, p2, eps4, W0):
    """``W(n)`` of (KR1c) and the crystal-frame flux ``A`` of the derivative terms at one
    point, from the gradient ``(p0, p1, p2)`` in the crystal's frame. A zero gradient takes
    n = (1, 0, 0) (the 2D solvers' atan2(0, 0) = 0) and A = 0, and so does a gradient so
    small that ``q^2`` would underflow (``q < 1e-150``: ``s / q^2`` is 0 / 0 there), which
    Kobayashi's sharp seed leaves in its liquid (psi's tail of 1e-80 and below after a few
    steps); above it the formula is unchanged, bit for bit."""
    q = p0 * p0 + p1 * p1 + p2 * p2
    if q < 1e-150:
        return W0 * (1.0 + eps4), 0.0, 0.0, 0.0
    s = p0 * p0 * p0 * p0 + p1 * p1 * p1 * p1 + p2 * p2 * p2 * p2
    W = W0 * (1.0 - 3.0 * eps4 + 4.0 * eps4 * s / (q * q))
    c = 16.0 * eps4 * W0 * W / q
    ratio = s / q
    return W, c * p0 * (p0 * p0 - ratio), c * p1 * (p1 * p1 - ratio), c * p2 * (p2 * p2 - ratio)


def tau_min_cubic(params: KarmaRappelParams) -> float:
    """Smallest ``tau(n) = tau0 a(n)^2`` of (KR1c): ``tau0 (1 - 5 eps4 / 3)^2`` (<111>)."""
    return params.tau0 * (1.0 - CUBIC_A_MIN_FACTOR * params.eps4) ** 2


def explicit_dt_limits_cubic(params: KarmaRappelParams, laplacian_radius: float,
                             gradient_radius: float) -> dict[str, float]:
    """:func:`explicit_dt_limits` for (KR1c) in 3D: the same rates over the smallest
    ``tau(n)`` of the cubic form (:func:`tau_min_cubic`). ``W_max`` is W0 (1 + eps4) in both;
    the 2D term ``2 W_max W'_max gradient_radius^2`` takes ``W'_max = 4.5 eps4 W0``
    (:data:`CUBIC_FLUX_FACTOR`: ``|A| <= 4.5 eps4 W0 W |grad phi|``, 4 in 2D)."""
    tau_min = tau_min_cubic(params)
    feedback = LATENT_FACTOR * params.coupling / tau_min
    heat = 2.0 / (laplacian_radius * params.diffusivity + feedback)
    rate = (laplacian_radius * params.W_max**2
            + 2.0 * params.W_max * CUBIC_FLUX_FACTOR * params.eps4 * params.W0
            * gradient_radius**2 + reaction_decay_rate(params))
    return {"heat": heat, "phase_field": 2.0 * tau_min / rate, "feedback": 2.0 / feedback}
