"""Kernel and weight functions against independent truths: unit integral (Eq. 7) and
derivatives by finite differences."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from sphpf.approx import mls, phs, rbf, sph

SPH_KERNELS = [sph.GAUSS, sph.CUBIC, sph.WENDLAND]


@pytest.mark.parametrize("kernel", SPH_KERNELS)
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_sph_kernel_integrates_to_one(kernel, dim):
    norm = sph.normalization(kernel, dim)
    q_max = {sph.GAUSS: 3.0, sph.CUBIC: 2.0, sph.WENDLAND: 2.0}[kernel]
    # integral over R^d of C w(|x|) with h = 1: surface of the unit sphere times radial integral
    surface = {1: 2.0, 2: 2.0 * math.pi, 3: 4.0 * math.pi}[dim]
    radial, _ = quad(lambda q: sph.kernel_shape(kernel, q)[0] * q ** (dim - 1), 0.0, q_max,
                     points=[1.0], limit=200)
    integral = norm * surface * radial
    # the Gaussian is truncated at R = 3, which loses the tail beyond (erfc-sized)
    tolerance = 2e-3 if kernel == sph.GAUSS else 1e-10
    assert integral == pytest.approx(1.0, abs=tolerance)


@pytest.mark.parametrize("kernel", SPH_KERNELS)
def test_sph_kernel_derivative(kernel):
    step = 1e-6
    for q in np.linspace(0.05, 1.95, 39):
        w_plus, _ = sph.kernel_shape(kernel, q + step)
        w_minus, _ = sph.kernel_shape(kernel, q - step)
        _, dw = sph.kernel_shape(kernel, q)
        assert dw == pytest.approx((w_plus - w_minus) / (2 * step), abs=1e-6)


@pytest.mark.parametrize("kind", [mls.CUBIC_SPLINE, mls.QUARTIC_SPLINE])
def test_mls_weight_derivative_and_support(kind):
    step = 1e-6
    for r in np.linspace(0.02, 0.98, 49):
        _, dw = mls.weight(kind, r)
        numeric = (mls.weight(kind, r + step)[0] - mls.weight(kind, r - step)[0]) / (2 * step)
        assert dw == pytest.approx(numeric, abs=1e-6)
    # both splines are C1 at the edge of the support and at r = 0.5
    assert mls.weight(kind, 1.0 - 1e-12)[0] == pytest.approx(0.0, abs=1e-9)
    assert mls.weight(kind, 1.0)[0] == 0.0


@pytest.mark.parametrize("kind", [rbf.GAUSSIAN, rbf.INVERSE_MULTIQUADRIC])
@pytest.mark.parametrize("reduction", [0, 1, 2])
@pytest.mark.parametrize("gamma", [0.01, 0.7, 10.0])
def test_rbf_radial_derivative(kind, reduction, gamma):
    step = 1e-5
    for r in np.linspace(0.1, 1.0, 10):
        phi, dphi_over_r = rbf.radial(kind, gamma, r * r, reduction)
        numeric = (rbf.radial(kind, gamma, (r + step) ** 2, reduction)[0]
                   - rbf.radial(kind, gamma, (r - step) ** 2, reduction)[0]) / (2 * step)
        assert dphi_over_r * r == pytest.approx(numeric, rel=1e-5, abs=1e-12)


@pytest.mark.parametrize("kind", [rbf.GAUSSIAN, rbf.INVERSE_MULTIQUADRIC])
@pytest.mark.parametrize("gamma", [0.01, 0.7, 10.0])
def test_rbf_reduced_basis_differs_by_a_quadratic_in_r(kind, gamma):
    """The reduced basis the builder uses is (phi - phi(0) [- c r^2]) times a constant:
    phi = scale * reduced + a [+ b r^2] must fit to rounding."""
    r2 = np.linspace(0.0, 1.0, 7)
    phi = np.array([rbf.radial(kind, gamma, t, 0)[0] for t in r2])
    used = {rbf.reduction_for(kind, gamma, degree) for degree in (0, 1, 2)} - {0}
    cases = {1: [np.ones_like(r2)], 2: [np.ones_like(r2), r2]}
    for reduction, basis in ((k, cases[k]) for k in sorted(used)):
        reduced = np.array([rbf.radial(kind, gamma, t, reduction)[0] for t in r2])
        # phi = s * reduced + poly(r^2): fit s and the polynomial, the residual is rounding
        design = np.column_stack([reduced] + basis)
        coef, *_ = np.linalg.lstsq(design, phi, rcond=None)
        assert np.abs(design @ coef - phi).max() < 1e-12 * np.abs(phi).max()


@pytest.mark.parametrize("power", phs.POWERS)
def test_polyharmonic_spline_and_its_radial_derivative(power):
    step = 1e-6
    for r in np.linspace(0.05, 2.0, 40):
        phi, dphi_over_r = phs.spline(r * r, power)
        assert phi == pytest.approx(r**power, rel=1e-14)
        numeric = (phs.spline((r + step) ** 2, power)[0]
                   - phs.spline((r - step) ** 2, power)[0]) / (2 * step)
        assert dphi_over_r * r == pytest.approx(numeric, rel=1e-7)
    assert phs.spline(0.0, power) == (0.0, 0.0)  # the matrix diagonal and the centre's own rhs
