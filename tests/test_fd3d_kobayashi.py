"""Kobayashi's model on the 3D FD grid (sphpf.solvers.fd3d, the grid3d stepper) and scene
seed in 3D, each against an independent truth: the 2D FD baseline on a field uniform along z
(Eq. 26's cubic form with n_z = 0 is its cos 4 theta, the divergence-form flux its cross
terms), the cube's symmetry of a corner seed (tips along x, y, z equal), and the refusals."""

import math

import numpy as np
import pytest
from conftest import composed

from sphpf import ConfigError
from sphpf.io import load
from sphpf.models.kobayashi import KobayashiParams
from sphpf.runner import run, validate
from sphpf.solvers import fd, fd3d


def disk_seed(nx, ny, dx, radius=0.12):
    x, y = (np.arange(nx) + 0.5) * dx, (np.arange(ny) + 0.5) * dx
    X, Y = np.meshgrid(x, y)
    return 0.5 * (1.0 - np.tanh((np.hypot(X - 0.2, Y - 0.17) - radius) / 0.02))


@pytest.mark.parametrize("theta0_degrees", [0.0, 30.0])
@pytest.mark.parametrize("points_2d, points_3d", [(5, 7), (9, 19)])
def test_a_field_uniform_along_z_steps_as_the_2d_baseline(points_2d, points_3d,
                                                          theta0_degrees):
    """eps_bar (1 - 3 delta + 4 delta sum n^4) with n_z = 0 is eps_bar (1 + delta cos 4
    theta), |grad psi|^2 eps deps/d(grad psi) the 2D cross fluxes eps eps' (-psi_y, psi_x),
    and the 7- and 19-point stencils on a z-invariant field the 5- and 9-point ones: 40 steps
    of a growing seed (a strong anisotropy, conductivities that differ, so k(psi) matters)
    agree with the 2D code (atan2 and cos there, polynomials here) to rounding."""
    params = KobayashiParams(delta=0.05, conductivity_liquid=1.0, conductivity_solid=1.5,
                             theta0=math.radians(theta0_degrees))
    nx, ny, nz, dx = 24, 20, 3, 0.02
    psi2 = disk_seed(nx, ny, dx)
    dt = 0.5 * min(fd.stable_dt(params, dx, points_2d)["dt_max"],
                   fd3d.stable_dt(params, dx, points_3d)["dt_max"])
    state2 = fd.new_state(psi2, np.full_like(psi2, params.T_melt))
    for _ in range(40):
        fd.step(state2, params, dx, dt, points_2d)
    grid = fd3d.Grid3(nx, ny, nz, dx)
    psi3 = np.broadcast_to(psi2, grid.shape).copy()
    state3 = fd3d.run(params, grid, psi3, np.full(grid.shape, params.T_melt), dt, 40,
                      points_3d)
    assert np.abs(state2.psi_interior - psi2).max() > 0.2  # the seed did grow
    assert np.abs(state2.T_interior - params.T_melt).max() > 0.1  # and released heat
    assert np.abs(state3.psi_interior - state2.psi_interior[None]).max() < 1e-12
    assert np.abs(state3.T_interior - state2.T_interior[None]).max() < 1e-12


def test_the_ray_sampler_is_exact_on_triquadratics_and_reads_the_wall_value_on_a_mirror():
    """3-point Lagrange per axis reproduces any polynomial of degree 2 in each coordinate;
    on a mirrored face it is the even wall formula, exact for ``a + b y^2``."""
    from sphpf.scenes.samplers3d import padded_grid_sampler

    grid = fd3d.Grid3(6, 5, 4, 0.1, (0.2, -0.1, 0.3))
    padded_axes = [np.concatenate([[a[0] - grid.dx], a, [a[-1] + grid.dx]])
                   for a in (grid.axis(0), grid.axis(1), grid.axis(2))]
    z, y, x = np.meshgrid(padded_axes[2], padded_axes[1], padded_axes[0], indexing="ij")

    def f(x, y, z):
        return 1.0 + 2.0 * x - 3.0 * y**2 + x * y * z + 0.5 * x**2 * z**2 - z

    rng = np.random.default_rng(1)
    lower = np.array(grid.origin)
    points = lower + rng.uniform(0.0, 1.0, (50, 3)) * np.array([0.6, 0.5, 0.4])
    sampled = padded_grid_sampler(f(x, y, z), lower, grid.dx)(points)
    np.testing.assert_allclose(sampled, f(*points.T), rtol=0, atol=1e-12)
    even = fd3d.Grid3(5, 5, 5, 0.1)
    field = 0.7 - 2.0 * even.axis(1) ** 2  # even in y about the face y = 0
    cells = np.broadcast_to(field[None, :, None], even.shape)
    on_face = np.array([[0.25, 0.0, 0.25]])
    value = padded_grid_sampler(np.pad(cells, 1, mode="edge"), np.zeros(3), 0.1)(on_face)
    assert value[0] == pytest.approx(0.7, abs=1e-13)


def seed_run(tmp_path, *overrides):
    config = validate(composed("scene=seed", "solver=fd", "solver.laplacian=19",
                               "scene.width=0.02", "t_end=0.015", "output.every=30",
                               "output.plot=false", *overrides))
    return load(run(config, tmp_path))


def test_a_corner_seed_grows_equal_arms_along_x_y_z_and_the_box_holds_the_octant(tmp_path):
    """The cubic crystal at theta0 = 0 has the cube's symmetry: in the octant the tips along
    x, y and z are equal to rounding (a wrong sign, stencil or ghost on one axis breaks it),
    and they start at the seed's radius (psi = 0.5 on r = R). A seed at the centre of the box
    of twice the side grows the same crystal: the box's centre planes are the octant's
    mirrors, so its tips along +x, +y, +z are the octant's to rounding too."""
    octant = seed_run(tmp_path / "octant", "geometry=octant", "geometry.length=0.4")
    box = seed_run(tmp_path / "box", "geometry=box", "geometry.length=0.8")
    assert octant.attrs["status"] == box.attrs["status"] == "completed"
    tips = {name: octant[name].values for name in ("tip_x", "tip_y", "tip_z")}
    assert tips["tip_x"][0] == pytest.approx(0.1, abs=1e-3)
    assert tips["tip_x"][-1] > 0.2  # it grew
    for name in ("tip_y", "tip_z"):
        np.testing.assert_allclose(tips[name], tips["tip_x"], rtol=1e-12, atol=0)
        np.testing.assert_allclose(box[name].values, tips["tip_x"], rtol=1e-12, atol=0)
    np.testing.assert_allclose(box["tip_x"].values, tips["tip_x"], rtol=1e-12, atol=0)
    np.testing.assert_array_equal(octant["tip_100"].values, tips["tip_x"])
    # the box holds eight octants
    np.testing.assert_allclose(box["solid_volume"].values, 8.0 * octant["solid_volume"].values,
                               rtol=1e-12)


def test_a_crystal_turned_90_degrees_about_z_is_the_same_crystal(tmp_path):
    """Rotation by 90 deg maps the cube onto itself: in the box, theta0 = 90 grows the
    theta0 = 0 crystal (to the rounding of cos 90 deg), its [100] tip the lab's y tip."""
    turned = seed_run(tmp_path / "90", "geometry=box", "geometry.length=0.6",
                      "model.theta0=90")
    plain = seed_run(tmp_path / "0", "geometry=box", "geometry.length=0.6")
    assert plain["tip_x"].values[-1] > 0.2
    np.testing.assert_allclose(turned["tip_100"].values, plain["tip_y"].values, rtol=1e-9)
    np.testing.assert_allclose(turned["tip_111"].values, plain["tip_111"].values, rtol=1e-9)


OCTANT = ("scene=seed", "geometry=octant", "geometry.length=0.4", "solver=fd")


@pytest.mark.parametrize("overrides, message", [
    (("narrow_band=dendrite",), r"narrow_band\.enabled = True is not allowed: the narrow "
                                r"band runs with solver=sph_pfm"),
    (("solver=sph_pfm",), r"particles = 'mesh' is not allowed: lattice for scene=seed on 3D"),
    (("model.mode=6",), r"model\.mode = 6 is not allowed: 4 in 3D"),
    (("model.theta0=30",), r"model\.theta0 = 30\.0 is not allowed"),
    (("scene.centre=[0.1,0.1,0.1]",), r"scene\.centre = \[0\.1, 0\.1, 0\.1\] is not allowed"),
    (("scene.radius=0.5",), r"scene\.radius = 0\.5 is not allowed"),
    (("solver.laplacian=13",), r"solver\.laplacian = 13 is not allowed: 7 or 19"),
    (("geometry=box", "scene.centre=[0.1,0.1,2.0]"), r"scene\.centre = .* inside the box"),
])
def test_bad_3d_seed_keys_are_refused_in_one_line_naming_the_key(overrides, message):
    base = ("narrow_band=off",) if not any("narrow_band" in o for o in overrides) else ()
    with pytest.raises(ConfigError, match=message) as refusal:
        validate(composed(*OCTANT, *base, *overrides, base=()))
    assert "\n" not in str(refusal.value)


def test_a_dt_on_the_3d_heat_bound_is_refused_naming_it(tmp_path):
    """The 19-point heat bound at dx = 0.02 is 2 / (16 / (3 dx^2) + K alpha gamma0 / (4 pi
    tau)) (the 2D 9-point one: the same radius); a dt on it is refused when the stepper is
    built."""
    feedback = 1.8 * 0.9 * 10.0 / (4.0 * math.pi * 3e-4)
    bound = 2.0 / (16.0 / (3.0 * 0.02**2) + feedback)
    assert fd3d.stable_dt(KobayashiParams(), 0.02, 19)["heat"] == pytest.approx(bound,
                                                                                rel=1e-12)
    config = validate(composed(*OCTANT, "narrow_band=off", f"dt={bound}", "t_end=0.001",
                               base=()))
    with pytest.raises(ConfigError, match="explicit heat limit"):
        run(config, tmp_path)


def test_a_3d_geometry_without_axis_plane_walls_is_refused_naming_it():
    with pytest.raises(ConfigError, match=r"geometry = 'sphere' is not allowed: one of "
                                          r"\['octant', 'box'\]") as refusal:
        validate(composed("scene=seed", "geometry=sphere", "solver=fd", "narrow_band=off",
                          base=()))
    assert "\n" not in str(refusal.value)
