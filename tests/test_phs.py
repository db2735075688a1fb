"""The polyharmonic spline RBF-FD family ``rbf_phs`` (sphpf/approx/phs.py): its polynomial
basis to degree 4, exact reproduction of its degree, the scale invariance that leaves it
without a shape parameter, and the peaks derivative error's order (Flyer et al. 2016: the
gradient's error is O(spacing^degree))."""

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import jittered_lattice

from sphpf.approx import FAMILIES, build_interpolants
from sphpf.approx.linalg import poly_basis, poly_size
from sphpf.config import Config, KernelConfig, ParticlesConfig
from sphpf.operators import gradient, interpolate
from sphpf.scenes.peaks import PeaksScene, run

H = FAMILIES["rbf_phs"].default_h
ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("degree", [0, 1, 2, 3, 4])
def test_poly_basis_lists_every_monomial_once_in_graded_lexicographic_order(dim, degree):
    s = np.random.default_rng(dim * 10 + degree).uniform(-1.0, 1.0, dim)
    expected = [math.prod(s[list(factors)]) for d in range(degree + 1)
                for factors in itertools.combinations_with_replacement(range(dim), d)]
    assert poly_size(dim, degree) == math.comb(dim + degree, dim) == len(expected)
    p = np.empty(poly_size(dim, degree))
    poly_basis(s, degree, p)
    np.testing.assert_allclose(p, expected, rtol=1e-15)


def monomials(points, degree):
    """Every monomial x^a y^b (a + b <= degree) at the points, with its gradient."""
    x, y = points.T
    for a in range(degree + 1):
        for b in range(degree + 1 - a):
            value = x**a * y**b
            dx = a * x ** max(a - 1, 0) * y**b
            dy = b * x**a * y ** max(b - 1, 0)
            yield (a, b), value, dx, dy


@pytest.mark.parametrize("power,degree", [(3, 2), (3, 3), (5, 3), (7, 3), (3, 4), (5, 4)])
def test_weights_reproduce_every_monomial_of_their_degree_to_round_off(power, degree):
    """On a lattice jittered by 30 % of the spacing: interpolation (Eq. 4) and the
    gradient's difference form (Eq. 19) exact on x^a y^b, a + b <= degree, measured
    against the monomials' own values and derivatives at the centres. Degree 4 takes the
    larger stencil its 15 terms need (kernel.h 3.2: 37 lattice neighbours)."""
    points, spacing = jittered_lattice(15, 0.3, seed=4)
    h = (H if degree < 4 else 3.2) * spacing
    inside = np.all((points > h) & (points < 1.0 - h), axis=1)  # full stencils
    centres = points[inside]
    interp = build_interpolants("rbf_phs", centres, points, h, degree=degree, power=power)
    assert interp.reproduction_error.max() < 1e-10
    out = np.empty(len(centres))
    grad = np.empty((2, len(centres)))
    # the difference form takes f_i from the support point that is the centre itself
    order = np.concatenate([np.flatnonzero(inside), np.flatnonzero(~inside)])
    ordered = build_interpolants("rbf_phs", points[order][:len(centres)], points[order], h,
                                 degree=degree, power=power)
    for (a, b), value, dx, dy in monomials(points, degree):
        interpolate(value, interp.indptr, interp.indices, interp.N, out)
        exact = centres[:, 0] ** a * centres[:, 1] ** b
        assert np.abs(out - exact).max() < 1e-11, (a, b)
        gradient(value[order], ordered.indptr, ordered.indices, ordered.dN, grad)
        assert np.abs(grad[0] - dx[inside]).max() < 1e-9, (a, b)
        assert np.abs(grad[1] - dy[inside]).max() < 1e-9, (a, b)
    # one degree more is not reproduced: the test can tell (x^(degree+1) misses)
    value = points[:, 0] ** (degree + 1)
    gradient(value[order], ordered.indptr, ordered.indices, ordered.dN, grad)
    exact = (degree + 1) * centres[:, 0] ** degree
    assert np.abs(grad[0] - exact).max() > 1e-6


def test_weights_do_not_depend_on_the_scale_of_the_coordinates():
    """r^power is homogeneous: the same stencil at 1000 times the size gives the same N and
    dN / 1000 (no shape parameter to tune with the spacing), where RBF-GE's exp(-gamma
    (r/h)^2) with a fixed gamma in unscaled units would change."""
    points, spacing = jittered_lattice(11, 0.3, seed=2)
    centres = points[np.all((points > 0.3) & (points < 0.7), axis=1)]  # full stencils
    small = build_interpolants("rbf_phs", centres, points, H * spacing)
    large = build_interpolants("rbf_phs", 1000.0 * centres, 1000.0 * points,
                               1000.0 * H * spacing)
    assert np.array_equal(small.indices, large.indices)
    np.testing.assert_allclose(large.N, small.N, atol=1e-10)
    np.testing.assert_allclose(1000.0 * large.dN, small.dN, atol=1e-8 * np.abs(small.dN).max())


def test_the_family_has_no_shape_parameter():
    assert not FAMILIES["rbf_phs"].uses_gamma
    assert "gamma" not in (ROOT / "conf" / "kernel" / "rbf_phs.yaml").read_text()


def peaks_error(n, degree=3, power=3):
    kernel = KernelConfig(family="rbf_phs", h=H, degree=degree, power=power)
    ds = run(Config(scene=PeaksScene(), kernel=kernel, particles=ParticlesConfig(n=n)))
    return float(ds.rel_error_dfdx), float(ds.rel_error_dfdy)


def observed_order(ns, errors):
    spacing = [6.0 / (n - 1) for n in ns]
    return float(np.polyfit(np.log(spacing), np.log(errors), 1)[0])


def test_peaks_gradient_error_converges_at_third_order_or_better():
    """Degree 3 (the default): n = 41 -> 81 per side. Measured 3.75 (d/dx) and 3.56 (d/dy):
    the interior's symmetric stencils cancel the odd error terms, the one-sided stencils at
    the edges keep the third order."""
    ns = (41, 81)
    errors = np.array([peaks_error(n) for n in ns])
    for column in (0, 1):
        assert observed_order(ns, errors[:, column]) >= 3.0
    # and the degree is what sets it: degree 2 converges at about 2
    quadratic = np.array([peaks_error(n, degree=2)[0] for n in ns])
    assert 1.5 < observed_order(ns, quadratic) < 2.5


@pytest.mark.slow
@pytest.mark.parametrize("power", [3, 5, 7])
def test_peaks_gradient_error_converges_at_third_order_from_41_to_161(power):
    """The issue's range, n = 41, 81, 161, for every power at degree 3: the fitted order of
    both derivatives >= 3 (measured r^3: 3.81 and 3.62)."""
    ns = (41, 81, 161)
    errors = np.array([peaks_error(n, power=power) for n in ns])
    for column in (0, 1):
        assert observed_order(ns, errors[:, column]) >= 3.0


def heat_on_random_particles(seed):
    from conftest import composed

    from sphpf.runner import validate
    from sphpf.scenes import heat

    return heat.run(validate(composed(
        "scene=heat", "geometry=square", "particles=random", "particles.spacing=0.2",
        f"seed={seed}", "kernel=rbf_phs", "steps=1")))


def test_on_unrelaxed_random_particles_the_spectrum_decides_draw_by_draw():
    """Plain uniform random points (900 on the square, the full spectrum computed): the
    operator of draw 0 has no growing mode and runs (measured max Re(lambda) 2.3e-13 at a
    spectral radius of 2.2e5, the near-coincident pairs' 1/r^2), that of draw 2 has one
    (measured max Re(lambda) 0.24 at 2.7e6) and is refused before any step."""
    from sphpf import NumericalError

    ds = heat_on_random_particles(0)
    assert float(ds.max_real_eigenvalue) <= 1e-9 * float(ds.spectral_radius)
    # hundreds of times a lattice's at this spacing: the near pairs set the time step
    assert float(ds.spectral_radius) > 1e5
    with pytest.raises(NumericalError, match="grow at any dt"):
        heat_on_random_particles(2)
