"""Every registered interpolant family in 3D, on a jittered cubic lattice (30 % of the
spacing): partition of unity, reproduction of linear and quadratic fields (values,
gradients, Eq. 34 interpolation) to round-off, the corrected Laplacian exact for quadratics,
and each SPH kernel's 3D normalisation integrated on a 3D lattice."""

import numpy as np
import pytest
from conftest import jittered_lattice

from sphpf.approx import FAMILIES, build_interpolants, rbf, sph
from sphpf.operators import gradient, interpolate, laplacian, laplacian_weights

# (family, degree): the SPH kernels at degree 0 (zero-order consistent), every other family
# at the degrees its basis takes in 3D.
CASES = [(name, degree) for name in sorted(FAMILIES)
         for degree in ((0,) if FAMILIES[name].default_degree == 0 else (1, 2))]


@pytest.fixture(scope="module")
def cube():
    return jittered_lattice(n=9, dim=3)


def build(name, points, spacing, degree, targets=None, **kw):
    return build_interpolants(name, points if targets is None else targets, points,
                              FAMILIES[name].default_h * spacing,
                              volume=np.full(len(points), spacing**3), degree=degree, **kw)


def interior(points, margin=0.3):
    return np.all((points > margin) & (points < 1 - margin), axis=1)


def fields(points, degree):
    """(f, grad f, lap f) of a linear and, for degree 2, a full quadratic in x, y, z."""
    x, y, z = points.T
    one = np.ones_like(x)
    out = [(1.0 + 2.0 * x - 3.0 * y + 0.5 * z, np.stack([2.0 * one, -3.0 * one, 0.5 * one]),
            0.0 * one)]
    if degree == 2:
        f = x * x - 2.0 * x * y + 0.5 * y * y + 1.5 * z * z + y * z - x * z + x
        g = np.stack([2 * x - 2 * y - z + 1, -2 * x + y + z, 3 * z + y - x])
        out.append((f, g, (2.0 + 1.0 + 3.0) * one))
    return out


@pytest.mark.parametrize("name,degree", CASES)
def test_partition_of_unity_and_reproduction_in_3d(name, degree, cube):
    points, spacing = cube
    interp = build(name, points, spacing, degree)
    assert interp.dN.shape == (3, len(interp.indices))
    sums = np.add.reduceat(interp.N, interp.indptr[:-1])
    np.testing.assert_allclose(sums, 1.0, atol=1e-10)  # Eq. 18
    assert interp.reproduction_error.max() < 1e-8  # the family's own degree, scaled units
    for f, g, _ in fields(points, degree):
        out = np.empty((3, len(points)))
        gradient(f, interp.indptr, interp.indices, interp.dN, out)
        if degree == 0:  # SPH: only constants are exact; the gradient of a linear field is
            # exact where the stencil is symmetric enough, which jitter breaks: no claim
            continue
        assert np.abs(out - g).max() / np.abs(g).max() < 1e-9


@pytest.mark.parametrize("name,degree", [c for c in CASES if c[1] > 0])
def test_eq34_interpolation_to_other_points_in_3d(name, degree, cube):
    points, spacing = cube
    targets = np.random.default_rng(5).uniform(0.1, 0.9, (150, 3))
    interp = build(name, points, spacing, degree, targets=targets)
    pairs = zip(fields(points, degree), fields(targets, degree), strict=True)
    for (f, _, _), (f_exact, _, _) in pairs:
        out = np.empty(len(targets))
        interpolate(f, interp.indptr, interp.indices, interp.N, out)
        np.testing.assert_allclose(out, f_exact, atol=1e-9)


@pytest.mark.parametrize("name,degree", CASES)
def test_corrected_laplacian_is_exact_for_quadratics_in_3d(name, degree, cube):
    points, spacing = cube
    interp = build(name, points, spacing, degree)
    weights = laplacian_weights(points, points, interp, "corrected")
    inner = interior(points)
    for f, _, lap in fields(points, 2):
        out = np.empty(len(points))
        laplacian(f, interp.indptr, interp.indices, weights, out)
        assert np.abs(out - lap)[inner].max() < 1e-8 * max(1.0, np.abs(lap).max())


def test_near_flat_rbf_ge_is_solved_in_double_double_in_3d(cube):
    """gamma = 0.01 at h = 2.5 spacings: condition numbers far past double precision, and
    the weights still reproduce quadratics (the double-double solve of rbf.EXTENDED_ABOVE)."""
    points, spacing = cube
    interp = build("rbf_ge", points, spacing, 2, gamma=0.01)
    extended = interp.condition > rbf.EXTENDED_ABOVE
    assert extended.mean() > 0.5 and interp.condition.max() > 1e10  # past double's reach
    assert interp.reproduction_error.max() < 1e-8


@pytest.mark.parametrize("kernel", [sph.GAUSS, sph.CUBIC, sph.WENDLAND])
def test_sph_kernel_integrates_to_one_on_a_3d_lattice(kernel):
    """The 3D constants (Wendland 21 / (256 pi) for (2 - R)^4 (2R + 1), i.e. the paper's
    21 / (16 pi h^3) for its (1 - R/2)^4 form; cubic 1 / (4 pi) for (2 - R)^3 - 4 (1 - R)^3,
    i.e. 1 / (pi h^3) for the usual 1 - 3/2 R^2 + 3/4 R^3; Gaussian pi^(-3/2)) summed over a
    fine cubic lattice (midpoint rule, h = 1)."""
    reach = sph.SUPPORT_FACTOR[kernel]
    step = reach / 40
    axis = np.arange(-reach + step / 2, reach, step)
    x, y, z = np.meshgrid(axis, axis, axis, indexing="ij")
    r = np.sqrt(x * x + y * y + z * z).ravel()
    w = np.array([sph.kernel_shape(kernel, q)[0] for q in r])
    integral = sph.normalization(kernel, 3) * w.sum() * step**3
    # the Gaussian is truncated at R = 3 (the tail beyond holds ~ 1e-3 of it in 3D)
    assert integral == pytest.approx(1.0, abs=2e-3 if kernel == sph.GAUSS else 2e-4)
