"""The 3D band's lattice anisotropy (issue 30's spurious eps4): the planar front's surface
energy on a lattice Laplacian (:func:`sphpf.discretization.band_stencil3d.front_energy`)
against the continuum's 2 sqrt(2) / 3 and the 7-point grid's leading anisotropy worked out
by hand; the band's ``isotropic_lap4_sextic`` stencil, its sixth moments direction-free
(checked on random directions, not on the module's harmonic basis) and its fronts' energy
anisotropy falling as s^6 where ``isotropic_lap4``'s falls as s^4."""

import math

import numpy as np
import pytest
from conftest import composed

from sphpf.discretization.band_stencil3d import (
    front_energy,
    front_eps4,
    lattice_stencil3d,
    stencil_report3d,
)

SPACING = 0.8
BAND = ["scene=kr_steady_tip", "geometry=octant", "solver=sph_pfm", "particles=lattice",
        "kernel=mls_s4", "narrow_band=fine_heat", f"narrow_band.spacing={SPACING:g}",
        f"particles.spacing={2 * SPACING:g}"]


@pytest.fixture(scope="module")
def stencils():
    """The band's shared stencil at 0.8 W0 (MLS-S4, the ball of 2.5 spacings) of each kind
    compared here."""
    kernel = composed(*BAND, base=()).kernel
    return {kind: lattice_stencil3d(kernel, SPACING, 25, 25, kind)
            for kind in ("isotropic_lap4", "isotropic_lap4_sextic")}


def seven_point():
    """The 7-point Laplacian in lattice units: 1 on the six faces."""
    ijk = np.vstack([np.eye(3, dtype=np.int64), -np.eye(3, dtype=np.int64)])
    return ijk, np.ones(6)


def test_a_fronts_energy_tends_to_the_continuums_and_the_7_point_anisotropy_to_its_own():
    """On the 7-point grid the front's energy is 2 sqrt(2) / 3 (the tanh profile's) as s ->
    0, and its anisotropy tends to the leading term worked out by hand: the grid's Dirichlet
    energy in Fourier is ``1/2 sum_i (k_i^2 - s^2 k_i^4 / 12)``, so a front along n loses
    ``s^2 / 24 sum_i n_i^4 int phi''^2 = s^2 / 24 sum_i n_i^4 4 sqrt(2) / 15``; against
    ``sigma0 (1 + eps4 (4 sum_i n_i^4 - 3))`` with sigma0 = 2 sqrt(2) / 3 that is eps4 =
    -s^2 / 240."""
    ijk, weights = seven_point()
    spacing = 0.1
    assert front_energy(ijk, weights / spacing**2, spacing, (1, 1, 1)) == \
        pytest.approx(2.0 * math.sqrt(2.0) / 3.0, rel=1e-3)
    fit = front_eps4(ijk, weights / spacing**2, spacing)
    assert fit["eps4"] == pytest.approx(-spacing**2 / 240.0, rel=3e-3)
    # and as s^2 (the next term is O(s^4)): 0.8 W0 reads -0.00290 (the crystal -0.00285)
    coarse = front_eps4(ijk, weights / 0.64, 0.8)["eps4"]
    assert coarse == pytest.approx(-0.64 / 240.0, rel=0.15)


def test_the_sextic_stencils_laplacian_is_fourth_order_with_direction_free_sixth_moments(
        stencils):
    """``sum_o w_o (o . k)^n`` of the Laplacian in lattice units over random directions k:
    ``2 |k|^2`` at n = 2, 0 at n = 4 (fourth order, as isotropic_lap4), and at n = 6 the
    same multiple of |k|^6 for every k, -8 (``isotropic_lap4``'s: -8 along <100>, -5.51
    along <110>, -5.36 along <111>, 2.4 apart over the 20 directions); the gradient rows
    are isotropic_lap4's; the unit Laplacian stays stable at about the same step."""
    new, old = stencils["isotropic_lap4_sextic"], stencils["isotropic_lap4"]
    k = np.random.default_rng(3).normal(size=(20, 3))
    k /= np.linalg.norm(k, axis=1)[:, None]

    def moments(stencil, n):
        return (SPACING**2 * stencil.laplacian) @ (stencil.ijk @ k.T) ** n

    assert np.allclose(moments(new, 2), 2.0, atol=1e-10)
    assert np.allclose(moments(new, 4), 0.0, atol=1e-10)
    sixth = moments(new, 6)
    assert np.allclose(sixth, -8.0, atol=1e-9)
    assert np.ptp(moments(old, 6)) > 2.0
    for rows in ("dNdx", "dNdy", "dNdz"):
        assert np.array_equal(getattr(new, rows), getattr(old, rows))
    bound, before = stencil_report3d(new), stencil_report3d(old)
    assert not bound.growing
    assert bound.dt_max == pytest.approx(before.dt_max, rel=0.01)


def test_the_sextic_stencil_cuts_the_fronts_anisotropy_and_it_falls_as_s6(stencils):
    """The fronts' energy anisotropy, the crystal's spurious eps4 in the sharp-interface
    limit: at 0.8 W0 isotropic_lap4 -1.70e-4 (the band's crystal in the benchmark
    -1.65e-4), the sextic stencil -3.2e-5 (the crystal -2.1e-5); from 0.8 to 0.4 W0 the
    first falls by 16 (s^4), the second by 94 (s^6 = 64 and the next term)."""
    def anisotropy(stencil, spacing):
        return front_eps4(stencil.ijk, SPACING**2 * stencil.laplacian / spacing**2,
                          spacing)["eps4"]

    old = [anisotropy(stencils["isotropic_lap4"], s) for s in (0.8, 0.4)]
    new = [anisotropy(stencils["isotropic_lap4_sextic"], s) for s in (0.8, 0.4)]
    assert old[0] == pytest.approx(-1.70e-4, rel=0.02)
    assert abs(new[0]) < 5e-5
    assert 12.0 < old[0] / old[1] < 20.0
    assert new[0] / new[1] > 50.0
