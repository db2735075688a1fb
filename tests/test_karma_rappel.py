"""Karma-Rappel model (sphpf.models.karma_rappel): parameter checks, the free energy and the
explicit bounds, against independent computations."""

import math

import numpy as np
import pytest

from sphpf import ConfigError
from sphpf.models import MODELS
from sphpf.models import karma_rappel as kr
from sphpf.models.karma_rappel import KarmaRappelParams


def test_registered_with_pfhub_defaults():
    assert MODELS["karma_rappel"] is KarmaRappelParams
    p = KarmaRappelParams()
    # PFHub benchmark 3's table, and lambda = D tau0 / (0.6267 W0^2)
    assert (p.W0, p.tau0, p.eps4, p.mode, p.theta0, p.diffusivity, p.undercooling) == \
        (1.0, 1.0, 0.05, 4, 0.0, 10.0, -0.3)
    assert p.coupling == pytest.approx(10.0 / 0.6267)
    assert p.tau_min == pytest.approx(0.95**2)


@pytest.mark.parametrize(("key", "value", "match"), [
    ("W0", 0.0, "W0 must be > 0"), ("tau0", -1.0, "tau0 must be > 0"),
    ("diffusivity", 0.0, "diffusivity must be > 0"), ("eps4", -0.01, "eps4 must be in"),
    ("eps4", 0.07, "eps4 must be in"), ("mode", 2.5, "mode must be an integer"),
    ("undercooling", -1.0, "undercooling must be in"), ("W0", math.nan, "W0 must be finite"),
    ("tau0", True, "tau0 must be a number"),
])
def test_bad_parameters_are_refused_naming_the_field(key, value, match):
    with pytest.raises(ConfigError, match=f"KarmaRappelParams.{match}"):
        KarmaRappelParams(**{key: value})


def test_reaction_is_minus_the_derivative_of_the_chemical_energy():
    p = KarmaRappelParams()
    phi = np.linspace(-1.0, 1.0, 41)
    h = 1e-6
    for U in (-0.3, 0.0, 0.2):
        derivative = (kr.chemical_energy(phi + h, U, p.coupling)
                      - kr.chemical_energy(phi - h, U, p.coupling)) / (2 * h)
        reaction = np.array([kr.reaction(v, U, p.coupling) for v in phi])
        assert np.allclose(reaction, -derivative, atol=1e-7)


def test_planar_profile_is_a_stationary_point_of_the_energy():
    """phi = -tanh(x / (sqrt 2 W0)) (solid at x < 0) at U = 0: W^2 phi'' + phi - phi^3 = 0."""
    x = np.linspace(-8, 8, 2001)
    phi = -np.tanh(x / math.sqrt(2.0))
    second = np.gradient(np.gradient(phi, x), x)
    residual = second + np.array([kr.reaction(v, 0.0, 1.0) for v in phi])
    assert np.abs(residual[5:-5]).max() < 1e-4


def test_reaction_decay_bound_is_tight():
    """-d(reaction)/dphi over phi in [-1, 1] and U between the undercooling and 0, sampled
    densely, stays under reaction_decay_rate and reaches it within 0.1 %."""
    p = KarmaRappelParams()
    phi, U = np.meshgrid(np.linspace(-1, 1, 2001), np.linspace(p.undercooling, 0.0, 61))
    g = 1 - phi**2
    decay = -(1 - 3 * phi**2 + 4 * p.coupling * U * phi * g)
    assert decay.max() <= kr.reaction_decay_rate(p) * (1 + 1e-12)
    assert decay.max() >= 0.999 * kr.reaction_decay_rate(p)
    assert kr.reaction_decay_rate(KarmaRappelParams(undercooling=0.0)) == 2.0


def test_explicit_limits_for_the_pfhub_defaults():
    """The limits at the 9-point FD radii for dx = 0.4, by hand from the formulas."""
    p = KarmaRappelParams()
    rho, g = 16.0 / 3.0 / 0.16, 1.0 / 0.4
    f = 0.5 * (10 / 0.6267) / 0.9025
    limits = kr.explicit_dt_limits(p, rho, g)
    assert limits["heat"] == pytest.approx(2 / (10 * rho + f))
    rate = rho * 1.05**2 + 2 * 1.05 * 0.2 * g**2 + kr.reaction_decay_rate(p)
    assert limits["phase_field"] == pytest.approx(2 * 0.9025 / rate)
    # the smallest tau(n) sets the limit: without anisotropy tau_min = tau0
    isotropic = kr.explicit_dt_limits(KarmaRappelParams(eps4=0.0), rho, g)
    assert isotropic["phase_field"] > limits["phase_field"]


def test_heat_limit_is_the_forward_euler_limit_of_the_discrete_laplacian():
    """Without latent heat the heat limit is 2 / (rho D): on a 1D mirrored Laplacian, one
    forward-Euler step's amplification of the checkerboard crosses 1 at that dt."""
    n, dx = 40, 0.4
    L = (np.diag(np.full(n - 1, 1.0), 1) + np.diag(np.full(n - 1, 1.0), -1)
         - 2 * np.eye(n))
    L[0, 0] = L[-1, -1] = -1.0  # mirrored ghosts
    L /= dx**2
    rho = float(np.abs(np.linalg.eigvalsh(L)).max())
    p = KarmaRappelParams()
    heat = 2.0 / (rho * p.diffusivity)
    growth = [np.abs(np.linalg.eigvals(np.eye(n) + s * heat * p.diffusivity * L)).max()
              for s in (0.99, 1.01)]
    assert growth[0] <= 1.0 + 1e-12 and growth[1] > 1.01  # the mean mode stays at 1
    assert kr.explicit_dt_limits(p, rho, 1 / dx)["heat"] < heat  # the feedback tightens it
