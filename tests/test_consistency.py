"""Consistency of every registered family on jittered particles (30 % of the spacing)."""

import numba
import numpy as np
import pytest
from conftest import bare_cloud_h, jittered_lattice

from sphpf.approx import FAMILIES, build_interpolants
from sphpf.operators import gradient, interpolate

POLYNOMIAL = [(name, degree) for name in FAMILIES for degree in FAMILIES[name].degrees
              if degree > 0]


def build(name, points, spacing, degree=None, **kw):
    return build_interpolants(name, points, points, bare_cloud_h(name) * spacing,
                              volume=np.full(len(points), spacing ** points.shape[1]),
                              degree=degree, **kw)


def grad(interp, f):
    out = np.empty((interp.dN.shape[0], len(f)))
    gradient(f, interp.indptr, interp.indices, interp.dN, out)
    return out


@pytest.mark.parametrize("name,degree", POLYNOMIAL)
def test_gradient_exact_for_polynomials_of_the_basis_degree(name, degree, jittered):
    points, spacing = jittered
    interp = build(name, points, spacing, degree)
    x, y = points.T
    fields = [(1.0 + 2.0 * x - 3.0 * y, (2.0 + 0 * x, -3.0 + 0 * x))]
    if degree >= 2:
        fields.append((x * x - 2.0 * x * y + 0.5 * y * y + x,
                       (2.0 * x - 2.0 * y + 1.0, -2.0 * x + y)))
    for f, (fx, fy) in fields:
        g = grad(interp, f)
        scale = np.abs(np.concatenate([fx, fy])).max()
        assert np.abs(g[0] - fx).max() / scale < 1e-9
        assert np.abs(g[1] - fy).max() / scale < 1e-9


@pytest.mark.parametrize("name", sorted(FAMILIES))
def test_difference_form_kills_constants_and_weights_sum_to_one(name, jittered):
    points, spacing = jittered
    interp = build(name, points, spacing)
    constant = np.full(len(points), 3.7)
    assert np.abs(grad(interp, constant)).max() == 0.0  # Eq. 19: (f_j - f_i) = 0 exactly
    sums = np.add.reduceat(interp.N, interp.indptr[:-1])
    np.testing.assert_allclose(sums, 1.0, atol=1e-10)  # partition of unity (Eq. 18)


def test_plain_sph_gradient_of_a_constant_is_not_zero(jittered):
    """Why Eq. 19 is used: Eq. 16's sum_j f_j grad N_ij misses constants at boundaries."""
    points, spacing = jittered
    interp = build("sph_wendland", points, spacing)
    plain = np.add.reduceat(interp.dN[0] * 3.7, interp.indptr[:-1])
    assert np.abs(plain).max() > 1.0


@pytest.mark.parametrize(
    "name,gamma,tolerance",
    [("rbf_ge", 1.0, 1e-10), ("rbf_ge", 0.1, 1e-9), ("rbf_ge", 0.01, 1e-9),
     ("rbf_ge", 0.001, 1e-9), ("rbf_imq", 1.0, 1e-10), ("rbf_imq", 10.0, 1e-9),
     ("rbf_phs", None, 1e-10)],
)
def test_rbf_interpolation_is_kronecker_delta(name, gamma, tolerance, jittered):
    points, spacing = jittered
    interp = build(name, points, spacing, gamma=gamma)
    rows = np.repeat(np.arange(len(points)), np.diff(interp.indptr))
    delta = (interp.indices == rows).astype(float)
    assert np.abs(interp.N - delta).max() < tolerance


@pytest.mark.parametrize("name,degree", POLYNOMIAL)
def test_interpolation_to_other_points_reproduces_the_basis(name, degree, jittered):
    points, spacing = jittered
    targets = np.random.default_rng(5).uniform(0.1, 0.9, (200, 2))
    interp = build_interpolants(name, targets, points, bare_cloud_h(name) * spacing,
                                degree=degree)

    def f(p):
        return 1.0 + p[:, 0] - 2.0 * p[:, 1] + (p[:, 0] * p[:, 1] if degree >= 2 else 0.0)

    out = np.empty(len(targets))
    interpolate(f(points), interp.indptr, interp.indices, interp.N, out)
    np.testing.assert_allclose(out, f(targets), atol=1e-9)


@pytest.mark.parametrize("name", ["rbf_ge", "mls_s4"])
@pytest.mark.parametrize("dim", [1, 3])
def test_other_dimensions(name, dim):
    points, spacing = jittered_lattice(n=9 if dim == 3 else 30, dim=dim)
    interp = build(name, points, spacing, degree=1 if name.startswith("rbf") else 2)
    f = 1.0 + points @ np.arange(1.0, dim + 1.0)
    g = grad(interp, f)
    for k in range(dim):
        np.testing.assert_allclose(g[k], k + 1.0, atol=1e-8)


def test_gamma_0001_is_built_finite_and_exact_on_linear_fields(jittered):
    """Near the flat limit (DESIGN note 7) on the jittered lattice: the default
    ``max_condition`` lets the local systems through (the refusal is the next test's, at a
    bound set low) and the weights are finite and exact on a linear field. The polynomial
    part makes the gradient of 2x + y exact up to round-off amplified by the systems'
    condition: measured 1.5e-13; the bound 1e-10 fails a weight off by 1e-10 where the
    old 1e-6 let through errors 1e4 times larger."""
    points, spacing = jittered
    interp = build("rbf_ge", points, spacing, gamma=0.001)  # no NumericalError
    assert np.isfinite(interp.N).all() and np.isfinite(interp.dN).all()
    x, y = points.T
    g = grad(interp, 2.0 * x + y)
    assert np.abs(g[0] - 2.0).max() < 1e-10
    assert np.abs(g[1] - 1.0).max() < 1e-10


def test_ill_conditioning_is_refused_with_the_condition_number(jittered):
    from sphpf import NumericalError

    points, spacing = jittered
    with pytest.raises(NumericalError, match=r"condition number .* exceeds kernel.max_condition"):
        build("rbf_ge", points, spacing, gamma=0.01, max_condition=1e8)


@pytest.mark.parametrize("name", ["rbf_ge", "mls_s4"])
def test_the_weights_do_not_depend_on_the_build_threads(name):
    # 1,600 centers: several chunks (over_chunks) for the threads to share; one thread is
    # one serial call over every center, the truth the threaded build must match bit for bit
    points, spacing = jittered_lattice(40)
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        serial = build(name, points, spacing)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)  # every thread Numba has
        threaded = build(name, points, spacing)
    finally:
        numba.set_num_threads(threads)
    for field in ("N", "dN", "condition", "reproduction_error"):
        assert np.array_equal(getattr(serial, field), getattr(threaded, field))
