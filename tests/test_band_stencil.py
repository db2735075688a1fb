"""The band's lattice stencil made isotropic (``narrow_band.stencil=isotropic``): exactness
on the polynomials it must reproduce, and its direction error one order higher than the
plain stencil's, measured on plane waves (the stencil's symbol against the exact one)."""

import math

import numpy as np
import pytest
from conftest import composed

from sphpf import ConfigError
from sphpf.discretization import band_stencil
from sphpf.runner import validate

SPACING = 0.1
FAMILIES = ("mls_s4", "rbf_ge", "sph_cubic")


def stencil(family, kind):
    config = composed(f"kernel={family}")
    return band_stencil.lattice_stencil(config.kernel, SPACING, 1000, kind)


def apply(weights, st, f):
    """``sum_o w_o (f(x_o) - f(0))``: how the band's kernels use the weights."""
    x, y = st.di * SPACING, st.dj * SPACING
    return float(np.sum(weights * (f(x, y) - f(0.0, 0.0))))


# f, its gradient at 0, its Laplacian at 0: every quadratic, the harmonic cubics and quartics
POLYNOMIALS = [
    (lambda x, y: 1.0 + 2 * x - y + 3 * x * x - x * y + 0.5 * y * y, (2.0, -1.0), 7.0),
    (lambda x, y: x**3 - 3 * x * y * y, (0.0, 0.0), 0.0),
    (lambda x, y: 3 * x * x * y - y**3, (0.0, 0.0), 0.0),
    (lambda x, y: x**4 - 6 * x * x * y * y + y**4, (0.0, 0.0), 0.0),
    (lambda x, y: x**3 * y - x * y**3, (0.0, 0.0), 0.0),
]


@pytest.mark.parametrize("family", FAMILIES)
def test_isotropic_stencil_is_exact_on_quadratics_and_harmonic_cubics_and_quartics(family):
    st = stencil(family, "isotropic")
    for f, (fx, fy), lap in POLYNOMIALS:
        assert apply(st.dNdx, st, f) == pytest.approx(fx, abs=1e-9)
        assert apply(st.dNdy, st, f) == pytest.approx(fy, abs=1e-9)
        assert apply(st.laplacian, st, f) == pytest.approx(lap, abs=1e-7)
    # the plain stencil is not exact on Re z^3 (the test can fail): d/dx Re z^3 is of
    # order h^2 times its third moments (lattice units), 0.62 for MLS-S4, 0.009 for RBF-GE
    plain = stencil(family, "plain")
    assert abs(apply(plain.dNdx, plain, POLYNOMIALS[1][0])) > 1e-3 * SPACING**2


def direction_error(st, kh):
    """The Laplacian's and the gradient's symbol on plane waves of wavenumber kh / spacing
    along the axis minus along the diagonal, relative to the exact -k^2 and k."""
    k = kh / SPACING
    x, y = st.di * SPACING, st.dj * SPACING
    lap, grad = [], []
    for angle in (0.0, math.pi / 4):
        kx, ky = k * math.cos(angle), k * math.sin(angle)
        phase = kx * x + ky * y
        lap.append(np.sum(st.laplacian * (np.cos(phase) - 1.0)) / -k**2)
        grad.append((math.cos(angle) * np.sum(st.dNdx * np.sin(phase))
                     + math.sin(angle) * np.sum(st.dNdy * np.sin(phase))) / k)
    return abs(lap[0] - lap[1]), abs(grad[0] - grad[1])


@pytest.mark.parametrize("family", ["mls_s4", "mls_s3", "sph_cubic"])
def test_isotropic_stencil_moves_the_direction_error_to_fourth_order(family):
    """Halving k h divides the plain stencil's axis-diagonal difference by ~4 (O(h^2)) and
    the isotropic one's by ~16 (O(h^4)); at k h = 0.2 it is 30x smaller or more. (RBF-GE
    near its flat limit is exact on higher degrees already: its plain stencil's difference
    is O(h^4) or smaller, and the correction does not lower it further.)"""
    at_02 = {}
    for kind, order in (("plain", 2.0), ("isotropic", 4.0)):
        st = stencil(family, kind)
        coarse, at_02[kind] = direction_error(st, 0.4), direction_error(st, 0.2)
        for c, f in zip(coarse, at_02[kind], strict=True):
            assert math.log2(c / f) == pytest.approx(order, abs=0.3)
    plain, iso = at_02["plain"], at_02["isotropic"]
    assert iso[0] < plain[0] / 30 and iso[1] < plain[1] / 30


@pytest.mark.parametrize("family", [*FAMILIES, "rbf_phs"])
def test_isotropic_stencil_stays_stable(family):
    report = band_stencil.stencil_report(stencil(family, "isotropic"))
    assert not report.growing
    plain = band_stencil.stencil_report(stencil(family, "plain"))
    assert report.dt_max == pytest.approx(plain.dt_max, rel=0.2)


def test_an_unknown_stencil_is_refused():
    with pytest.raises(ConfigError, match=r"narrow_band\.stencil"):
        validate(composed("narrow_band=on", "particles.spacing=0.04",
                          "narrow_band.stencil=hexagonal"))


def test_a_kobayashi_band_runs_on_the_isotropic_stencil(tmp_path):
    """The seed at a wall of test_band on the isotropic stencil: psi bounded, the margin
    open, the latent heat balanced, and the arms along the wall mirror-symmetric."""
    from test_band import BAND_MIRROR_TOLERANCE, WALL_CASES, assert_band_sane, band_run

    ds = band_run(tmp_path, *WALL_CASES["seed_at_wall"], "narrow_band.stencil=isotropic")
    assert ds.attrs["band_stencil"] == "isotropic"
    assert_band_sane(ds)
    up, down = ds.tip_distance_arm.values[-1, [1, 3]]  # measured 1.4e-9 relative
    assert up == pytest.approx(down, rel=BAND_MIRROR_TOLERANCE)


def test_band_coefficients_are_eq26_at_the_stencil_gradient():
    """``band_coefficients`` (Eq. 26 by complex powers, one row per node) against Eq. 26
    at ``theta = atan2`` of the same stencil gradient, on a random psi with a random
    theta0 per node (a zero gradient included: theta = 0)."""
    from sphpf.solvers.band_kernels import band_coefficients

    kernel = composed("kernel=mls_s4").kernel
    nx = 24
    stencil = band_stencil.lattice_stencil(kernel, 0.02, nx, "isotropic")
    rng = np.random.default_rng(3)
    psi = rng.uniform(0.0, 1.0, nx * nx)
    theta0 = rng.uniform(-math.pi, math.pi, nx * nx)
    inner = np.array([j * nx + i for j in range(4, nx - 4) for i in range(4, nx - 4)])
    flat = inner[len(inner) // 2]
    psi[flat + stencil.offsets] = 0.7  # a node whose stencil is level: zero gradient
    eps_bar, delta, mode = 0.01, 0.02, 4
    rotation = np.column_stack([np.cos(mode * theta0), np.sin(mode * theta0)])
    coef = np.zeros((nx * nx, 3))
    band_coefficients(psi, inner, stencil.offsets, stencil.dNdx, stencil.dNdy, eps_bar, delta,
                      mode, rotation, coef)
    differences = psi[inner[:, None] + stencil.offsets[None, :]] - psi[inner, None]
    gx, gy = differences @ stencil.dNdx, differences @ stencil.dNdy
    assert gx[len(inner) // 2] == 0.0 and gy[len(inner) // 2] == 0.0
    phase = mode * (np.arctan2(gy, gx) - theta0[inner])
    eps = eps_bar * (1.0 + delta * np.cos(phase))
    deps = -eps_bar * delta * mode * np.sin(phase)
    expected = np.column_stack([eps**2, eps * deps * gy, eps * deps * gx])
    np.testing.assert_allclose(coef[inner], expected, rtol=1e-12, atol=1e-18)


def patch_matrix(st, n):
    """The band's unit Laplacian on an ``n x n`` periodic lattice patch, as a matrix."""
    import scipy.sparse as sp

    ids = np.arange(n * n)
    i, j = ids % n, ids // n
    rows, cols, vals = [], [], []
    for di, dj, w in zip(st.di, st.dj, st.laplacian, strict=True):
        if di == 0 and dj == 0:
            continue
        rows.append(ids)
        cols.append(((j + dj) % n) * n + (i + di) % n)
        vals.append(np.full(n * n, w))
    off = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                        shape=(n * n, n * n))
    return off - sp.diags(np.asarray(off.sum(axis=1)).ravel())


@pytest.mark.parametrize("family", FAMILIES)
def test_stencil_report_is_the_patch_matrix_spectrum(family):
    """The band's bound from the stencil's Fourier symbol against the dense spectrum of its
    periodic patch matrix (the same operator, eigensolved; its Gershgorin bound from the
    matrix's rows)."""
    from sphpf.stability import forward_euler_report

    ours = band_stencil.stencil_report(stencil(family, "isotropic"), n=24)
    dense = forward_euler_report(patch_matrix(stencil(family, "isotropic"), n=24))
    assert ours.method == "symbol" and dense.method == "dense"
    assert ours.dt_max == pytest.approx(dense.dt_max, rel=1e-12)
    assert ours.spectral_radius == pytest.approx(dense.spectral_radius, rel=1e-12)
    assert ours.growing == dense.growing is False
    assert ours.gershgorin_dt == pytest.approx(dense.gershgorin_dt, rel=1e-13)
