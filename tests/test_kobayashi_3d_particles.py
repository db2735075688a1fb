"""Kobayashi's model in 3D on lattice particles (:mod:`sphpf.solvers.sph_pfm3d`, ``scene=seed
geometry=octant solver=sph_pfm particles=lattice narrow_band=off``) and on the 3D band
(:mod:`sphpf.steppers.band3d`, ``narrow_band=fine_heat``): against the 19-point FD grid of
the same case and its spacing-extrapolated limit, the band against the all-particle run,
the octant's axis permutations at 0 and 45 degrees, and the one-line refusals."""

import numpy as np
import pytest
from conftest import composed

from sphpf import ConfigError
from sphpf.io import load
from sphpf.runner import run, validate

# test_fd3d_kobayashi's octant case: a tanh seed of radius 0.1 (width 0.02) at the corner of
# an octant of side 0.4 at the paper's parameters, to t = 0.015 (the tips from 0.1 to 0.31)
CASE = ["scene=seed", "geometry=octant", "geometry.length=0.4", "scene.width=0.02",
        "t_end=0.015", "output.every=30", "output.plot=false"]
PARTICLES = ["solver=sph_pfm", "particles=lattice", "kernel=mls_s4", "narrow_band=off"]
FD19 = ["solver=fd", "solver.laplacian=19", "narrow_band=off"]
BAND = ["solver=sph_pfm", "particles=lattice", "kernel=mls_s4", "narrow_band=fine_heat",
        "narrow_band.spacing=0.02", "particles.spacing=0.04"]
#: the 19-point grid's tip along x at t = 0.015, Richardson-extrapolated (second order)
#: from cells of 0.01 and 0.005 (measured: 0.30154 at 0.02, 0.30980 at 0.01, 0.31160 at
#: 0.005; the differences fall by 4.6)
GRID_LIMIT = 0.31220


def result(tmp_path, name, *overrides):
    return load(run(composed(*CASE, *overrides, base=()), tmp_path / name))


@pytest.fixture(scope="module")
def particles(tmp_path_factory):
    return result(tmp_path_factory.mktemp("kobayashi_particles"), "particles", *PARTICLES)


def test_the_particles_tip_follows_the_19_point_grid_of_the_same_case(tmp_path, particles):
    """Lattice particles (MLS-S4, the default isotropic_lap4 stencil, mirror ghosts, nodes 0,
    0.02, ..., 0.4) against the 19-point FD cells (centres (i + 1/2) 0.02) of the same
    spacing, octant, seed and parameters, each at 0.9 of its own dt bound. Measured at
    t = 0.015: particles 0.30869, grid 0.30154 (+2.4 %); the grid's own error at 0.02 is
    -3.4 % from its extrapolated limit (:data:`GRID_LIMIT`), the particles' -1.1 %. The
    tolerances: the two within 4 % (the grid's error with a sixth to spare), the particles
    within 2 % of the limit, and above the grid (it lags at this spacing, as the 3D
    Karma-Rappel particles' test finds). (9261 particles, 206 steps, 80 s whole with the
    build at load 3; 8000 cells, 147 steps, 17 s; one Numba thread.)"""
    fd = result(tmp_path, "fd", *FD19)
    assert particles.attrs["solver"] == "sph_pfm" and fd.attrs["solver"] == "fd"
    assert particles.attrs["particles"] == 21**3
    tip_p, tip_f = float(particles.tip_x[-1]), float(fd.tip_x[-1])
    assert float(particles.t[-1]) == pytest.approx(0.015, abs=1e-4)
    assert tip_p == pytest.approx(tip_f, rel=0.04)
    assert tip_p == pytest.approx(GRID_LIMIT, rel=0.02)
    assert tip_p > tip_f
    assert float(particles.tip_x[0]) == pytest.approx(0.1, abs=1e-3)  # the seed's radius
    assert np.all(np.diff(particles.tip_x.values) > 0)
    volume_p, volume_f = float(particles.solid_volume[-1]), float(fd.solid_volume[-1])
    assert volume_p == pytest.approx(volume_f, rel=0.1)


def test_the_crystal_grows_equal_arms_along_the_three_axes(particles):
    """At theta0 = 0 the octant, its lattice, the mirror ghosts and the cubic crystal are
    unchanged by x <-> y <-> z: the tips along the three axes (the six arms of the unfolded
    crystal) are equal to round-off, [100] is x, and the [110] and [111] rays run between
    the arms, behind their tips."""
    tips = {name: particles[name].values for name in ("tip_x", "tip_y", "tip_z")}
    for name in ("tip_y", "tip_z"):
        np.testing.assert_allclose(tips[name], tips["tip_x"], rtol=1e-12, atol=0)
    np.testing.assert_array_equal(particles.tip_100.values, tips["tip_x"])
    assert float(particles.tip_111[-1]) < float(particles.tip_110[-1]) < tips["tip_x"][-1]


def test_a_crystal_turned_45_degrees_keeps_the_x_y_mirror(tmp_path):
    """Turned by 45 deg about z, the crystal's [100] lies on the diagonal x = y: the swap x
    <-> y maps the octant, its lattice and the crystal onto themselves, so the tips along x
    and along y are equal to round-off, the [100] tip (on the diagonal) ahead of them, and
    the [001] arm along z still grows."""
    turned = result(tmp_path, "45", *PARTICLES, "model.theta0=45", "t_end=0.008")
    np.testing.assert_allclose(turned.tip_y.values, turned.tip_x.values, rtol=1e-12, atol=0)
    direction = np.array([float(a) for a in str(turned.tip_100.attrs["direction"])
                          .strip("[]").split(",")])  # a string in the netCDF file
    np.testing.assert_allclose(direction, [2**-0.5, 2**-0.5, 0.0], atol=1e-15)
    assert float(turned.tip_100[-1]) > float(turned.tip_x[-1])
    assert float(turned.tip_z[-1]) > 0.15


def test_the_band_follows_the_all_particle_run(tmp_path, particles):
    """psi and T on band nodes of 0.02 over domain particles of 0.04 (T), against every
    particle at 0.02 (:func:`particles`), both with the particles' default stencil
    (isotropic_lap4) and psi's step matched: the band's psi bound (its stencil's, 1.815e-4)
    is 2.2 times the particles' step (their heat bound), so ``scene.dt_safety=0.401`` puts
    it at the particles' 7.28e-5. Measured at t = 0.015: tip 0.30841 against 0.30865
    (-0.08 %), solid volume 0.013976 against 0.013989 (-0.09 %). At the band's own bound
    (dt_psi = 1.63e-4, dt / tau = 0.54) the tip is 0.30646 (-0.71 %; plain stencils: 0.30778
    against 0.31007, -0.74 %; T on particles of 0.02 too: 0.30705, -0.52 %): explicit
    Euler's error in time at Kobayashi's tau, not the band's. The tolerance, 0.3 %, holds
    the matched run with room and refuses the time-step error."""
    banded = result(tmp_path, "band", *BAND, "narrow_band.stencil=isotropic_lap4",
                    "scene.dt_safety=0.401")
    particle_dt = 0.9 * float(particles.attrs["dt_bound"])  # dt=auto: 0.9 of the bound
    assert banded.attrs["band_dt_psi"] == pytest.approx(particle_dt, rel=0.02)
    assert banded.attrs["status"] == "completed" and banded.attrs["narrow_band"] == "on"
    assert banded.attrs["particles"] == 11**3 and banded.attrs["fine_heat"] == "on"
    tip_b = np.interp(0.015, banded.t.values, banded.tip_x.values)
    tip_p = np.interp(0.015, particles.t.values, particles.tip_x.values)
    assert tip_b == pytest.approx(tip_p, rel=0.003)
    volume_b, volume_p = (np.interp(0.015, ds.t.values, ds.solid_volume.values)
                          for ds in (banded, particles))
    assert volume_b == pytest.approx(volume_p, rel=0.003)
    np.testing.assert_allclose(banded.tip_y.values, banded.tip_x.values, rtol=1e-12, atol=0)
    np.testing.assert_allclose(banded.tip_z.values, banded.tip_x.values, rtol=1e-12, atol=0)
    # the latent heat K dpsi returns to the particles through the transposed rows: sum_d V_d
    # (T_d - T_d^0) = K sum_b V_b dpsi_b to round-off (measured: 3e-16 of it at the end)
    np.testing.assert_allclose(banded.heat_gained.values, banded.latent_released.values,
                               rtol=1e-12, atol=1e-15)
    assert banded.band_rebuilds.values[-1] >= 1  # the band followed the tip
    assert np.all(banded.band_margin.values > 0)


OCTANT = ["scene=seed", "geometry=octant", "geometry.length=0.4", "solver=sph_pfm",
          "particles=lattice"]


@pytest.mark.parametrize("overrides, message", [
    (["particles=random", "narrow_band=off"], r"particles = 'random' is not allowed: lattice"),
    (["narrow_band=off", "particles.spacing=0.03"],
     r"particles\.spacing = 0\.03 is not allowed: a whole fraction"),
    (["narrow_band=off", "model.mode=6"], r"model\.mode = 6 is not allowed: 4 on 3D particles"),
    (["narrow_band=off", "solver.heat_substeps=2"], r"solver\.heat_substeps = 2 is not allowed"),
    (["narrow_band=fine_heat", "model.conductivity_solid=2"],
     r"model\.conductivity_solid = 2\.0 is not allowed: model\.conductivity_liquid = 1\.0"),
    (["narrow_band=fine_heat", "narrow_band.spacing=0.02", "particles.spacing=0.05"],
     r"particles\.spacing = 0\.05 is not allowed: a whole multiple of narrow_band\.spacing"),
])
def test_what_3d_kobayashi_particles_do_not_take_is_refused_in_one_line(overrides, message):
    with pytest.raises(ConfigError, match=message) as refusal:
        validate(composed(*OCTANT, *overrides, base=()))
    assert "\n" not in str(refusal.value)
