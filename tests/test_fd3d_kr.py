"""The 3D FD baseline of the Karma-Rappel model (sphpf.solvers.fd3d, the grid3d stepper, scene
kr_steady_tip in 3D) and the effective-anisotropy estimator (sphpf.crystal_shape), each
against an independent truth: the 2D FD baseline on a field uniform along z, the planar
equilibrium profile at U = 0 (its discrete error at second order), the octant's symmetry
under a permutation of the axes, the conservation of U - phi / 2, the seed's analytic radius,
and an analytic crystal of known eps4."""

import math

import numpy as np
import pytest
from conftest import composed

from sphpf import ConfigError
from sphpf import crystal_shape as cs
from sphpf.io import load
from sphpf.models.karma_rappel import KarmaRappelParams
from sphpf.runner import run, validate
from sphpf.solvers import fd, fd3d

GROWTH = KarmaRappelParams(eps4=0.05, diffusivity=2.0, undercooling=-0.55)


def corner_seed_2d(nx, ny, dx, radius=8.0):
    x, y = (np.arange(nx) + 0.5) * dx, (np.arange(ny) + 0.5) * dx
    X, Y = np.meshgrid(x, y)
    return np.tanh((radius - np.hypot(X, Y)) / math.sqrt(2.0))


@pytest.mark.parametrize("theta0_degrees", [0.0, 30.0])
@pytest.mark.parametrize("points_2d, points_3d", [(5, 7), (9, 19)])
def test_a_field_uniform_along_z_steps_as_the_2d_baseline(points_2d, points_3d,
                                                          theta0_degrees):
    """(KR1c) with n_z = 0 is (KR1) with mode 4 and A the 2D cross fluxes; the 7- and
    19-point stencils on a z-invariant field are the 5- and 9-point ones: 60 growth steps of a
    corner seed agree with the 2D code (atan2 and cos 4 theta there, polynomials here) to
    rounding, with the crystal turned about z too."""
    params = KarmaRappelParams(eps4=0.05, diffusivity=2.0, undercooling=-0.55,
                               theta0=math.radians(theta0_degrees))
    nx, ny, nz, dx = 24, 20, 4, 0.8
    phi2 = corner_seed_2d(nx, ny, dx)
    dt = 0.5 * min(fd.stable_dt(params, dx, points_2d)["dt_max"],
                   fd3d.stable_dt(params, dx, points_3d)["dt_max"])
    state2 = fd.new_state(phi2, np.full_like(phi2, params.undercooling))
    for _ in range(60):
        fd.step(state2, params, dx, dt, points_2d)
    grid = fd3d.Grid3(nx, ny, nz, dx)
    phi3 = np.broadcast_to(phi2, grid.shape).copy()
    state3 = fd3d.run(params, grid, phi3, np.full(grid.shape, params.undercooling), dt, 60,
                      points_3d)
    assert np.abs(state2.psi_interior - phi2).max() > 0.3  # the seed did grow
    assert np.abs(state3.psi_interior - state2.psi_interior[None]).max() < 1e-12
    assert np.abs(state3.T_interior - state2.T_interior[None]).max() < 1e-12


@pytest.mark.parametrize("laplacian", [7, 19])
def test_planar_front_at_melting_is_the_equilibrium_profile_at_second_order(laplacian):
    """phi = -tanh((z - z_f) / (sqrt 2 W)) with U = 0 is a steady solution of (KR3) for a
    front normal to <100>, where W(n) = W0 (1 + eps4): after 5 tau0 the discrete field differs
    from it by O(dx^2) (the profile the grid holds), and the front has not moved."""
    params = KarmaRappelParams(eps4=0.0171, diffusivity=2.0, undercooling=0.0)
    width = math.sqrt(2.0) * params.W0 * (1.0 + params.eps4)
    front, errors = 7.13, []
    for dx in (0.8, 0.4, 0.2):
        grid = fd3d.Grid3(3, 3, int(round(16.0 / dx)), dx)
        z = grid.axis(2)
        profile = -np.tanh((z - front) / width)
        dt = 0.9 * fd3d.stable_dt(params, dx, laplacian)["dt_max"]
        state = fd3d.run(params, grid, np.broadcast_to(profile[:, None, None], grid.shape),
                         np.zeros(grid.shape), dt, int(round(5.0 / dt)), laplacian)
        phi = state.psi_interior
        assert np.ptp(phi, axis=(1, 2)).max() == 0.0  # planar: every column alike
        errors.append(np.abs(phi[:, 1, 1] - profile).max())
        k = int(np.flatnonzero((phi[:-1, 1, 1] > 0) & (phi[1:, 1, 1] <= 0))[0])
        moved = z[k] + phi[k, 1, 1] / (phi[k, 1, 1] - phi[k + 1, 1, 1]) * dx - front
        assert abs(moved) < 0.01 * params.W0
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert orders == pytest.approx([2.0, 2.0], abs=0.15)


def ellipsoid_seed(grid, axes=(9.0, 7.0, 5.5)):
    x = grid.centres()
    r = np.sqrt(np.sum((x / np.array(axes)) ** 2, axis=1)) * min(axes)
    return np.tanh((min(axes) - r) / math.sqrt(2.0)).reshape(grid.shape)


@pytest.mark.parametrize("laplacian", [7, 19])
def test_the_octant_step_commutes_with_a_permutation_of_the_axes(laplacian):
    """The cubic crystal in the octant has the cube's symmetry: growing a seed with the x
    and z axes swapped gives the swapped result (a wrong sign, stencil or ghost on one axis
    breaks it). The seed is an ellipsoid, symmetric under no permutation."""
    grid = fd3d.Grid3(16, 16, 16, 0.8)
    phi0 = ellipsoid_seed(grid)
    dt = 0.9 * fd3d.stable_dt(GROWTH, grid.dx, laplacian)["dt_max"]
    U0 = np.full(grid.shape, GROWTH.undercooling)
    a = fd3d.run(GROWTH, grid, phi0, U0, dt, 80, laplacian)
    b = fd3d.run(GROWTH, grid, np.ascontiguousarray(phi0.transpose(2, 1, 0)), U0, dt, 80,
                 laplacian)
    assert np.abs(a.psi_interior - phi0).max() > 0.3
    assert np.abs(b.psi_interior.transpose(2, 1, 0) - a.psi_interior).max() < 1e-12
    assert np.abs(b.T_interior.transpose(2, 1, 0) - a.T_interior).max() < 1e-12


def test_u_minus_half_phi_is_conserved_by_the_mirrored_grid():
    """(KR4) with zero flux on every face conserves ``sum (U - phi / 2)`` exactly: the
    latent heat is dphi / 2 and the Laplacian's face fluxes cancel in pairs."""
    grid = fd3d.Grid3(14, 12, 10, 0.8)
    phi0 = ellipsoid_seed(grid)
    U0 = np.full(grid.shape, GROWTH.undercooling)
    dt = 0.9 * fd3d.stable_dt(GROWTH, grid.dx, 19)["dt_max"]
    state = fd3d.run(GROWTH, grid, phi0, U0, dt, 200, 19)
    before = np.sum(U0 - 0.5 * phi0)
    after = np.sum(state.T_interior - 0.5 * state.psi_interior)
    assert np.sum(state.psi_interior - phi0) > 50.0  # solid grew, heat was released
    assert after == pytest.approx(before, abs=1e-10 * abs(before))


def test_the_3d_dt_bound_is_the_cubic_forms_and_a_dt_over_it_is_refused():
    """tau(n) is smallest along <111> in 3D (tau0 (1 - 5 eps4 / 3)^2), so the 3D bound is
    below the 2D one at the same radius; a dt on the bound is refused naming it."""
    params = KarmaRappelParams(eps4=0.05, diffusivity=2.0, undercooling=-0.55)
    assert fd3d.stable_dt(params, 0.8, 19)["heat"] < fd.stable_dt(params, 0.8, 9)["heat"]
    limits = fd3d.stable_dt(params, 0.8, 7)
    with pytest.raises(ConfigError, match="heat limit"):
        fd3d.check_dt(params, 0.8, limits["heat"], 7)
    fd3d.check_dt(params, 0.8, 0.99 * limits["dt_max"], 7)


OCTANT = ["scene=kr_steady_tip", "geometry=octant", "geometry.length=20", "solver=fd",
          "narrow_band=off", "model.undercooling=-0.45", "model.eps4=0.0171"]


@pytest.mark.parametrize("overrides, message", [
    (["solver.laplacian=13"], r"solver.laplacian = 13 is not allowed: 7 or 19 \(solver=fd on "
                              r"a 3D geometry; 5 and 9 name their 3D analogues"),
    (["solver.laplacian=19", "geometry=square"], "solver.laplacian = 19 is not allowed: 5 or 9"),
    (["solver.laplacian=19", "model.theta0=30"], "model.theta0"),
    (["solver.laplacian=19", "narrow_band=on"], "narrow_band"),
    (["solver=sph_pfm", "particles=random"], "particles = 'random' is not allowed: lattice"),
])
def test_bad_3d_keys_are_refused_in_one_line_naming_the_key(overrides, message):
    with pytest.raises(ConfigError, match=message) as refusal:
        validate(composed(*OCTANT, *overrides, base=()))
    assert "\n" not in str(refusal.value)


@pytest.mark.parametrize("named, stencil", [(9, 19), (5, 7)])
def test_the_2d_stencil_names_run_their_3d_analogues(tmp_path, named, stencil):
    """``solver=fd`` on the octant with the FD default ``solver.laplacian`` (9), or 5, runs
    the 19- (7-) point stencil: the same steps and tips as naming it, bit for bit."""
    tips = {}
    for laplacian in (named, stencil):
        config = composed(*OCTANT, f"solver.laplacian={laplacian}", "t_end=6",
                          "scene.velocity_window=4", "scene.record_interval=2",
                          "scene.radius=5", base=())
        ds = load(run(config, tmp_path / str(laplacian)))
        assert ds.attrs["fd_laplacian"] == stencil
        tips[laplacian] = ds["tip_phi0"].values
    np.testing.assert_array_equal(tips[named], tips[stencil])


def test_3d_kr_steady_tip_run_records_the_seed_radius_then_a_growing_tip(tmp_path):
    """Through the runner, the driver and the grid3d stepper: at t = 0 the recorded tip on
    the x axis is the seed's radius (phi = 0 on r = R), the solid volume that of the diffuse
    ball's octant, ``int (1 + tanh((R - r) / (sqrt 2 W0))) / 2 dV = (pi / 2) (R^3 / 3 +
    pi^2 R W0^2 / 6)`` (the Sommerfeld expansion, exact for the r^2 weight up to e^(-sqrt 2
    R / W0)); the tip then advances, its velocity positive, and ``U - phi / 2`` summed over
    the final cells is the initial one."""
    config = composed(*OCTANT, "solver.laplacian=19", "t_end=30", "scene.velocity_window=10",
                      "scene.record_interval=2", "scene.radius=6", base=())
    ds = load(run(config, tmp_path))
    assert ds.attrs["status"] == "completed" and ds.attrs["fd_laplacian"] == 19
    tip = ds["tip_phi0"].values
    assert tip[0] == pytest.approx(6.0, abs=2e-3)
    diffuse_ball = 0.5 * math.pi * (6.0**3 / 3.0 + math.pi**2 * 6.0 / 6.0)
    assert float(ds["solid_area"][0]) == pytest.approx(diffuse_ball, rel=1e-4)
    assert np.all(np.diff(tip) > 0) and tip[-1] > 8.0
    assert float(ds["tip_velocity"][-1]) > 0.0
    cells = len(ds["node"])
    phi, U = ds["psi"].values[-1], ds["T"].values[-1]
    grid = fd3d.Grid3(25, 25, 25, 0.8)
    phi0 = np.tanh((6.0 - np.linalg.norm(grid.centres(), axis=1)) / math.sqrt(2.0))
    assert cells == grid.nx * grid.ny * grid.nz
    assert np.sum(U - 0.5 * phi) == pytest.approx(np.sum(-0.45 - 0.5 * phi0), rel=1e-10)


@pytest.mark.parametrize("rotation_degrees", [0.0, 30.0])
@pytest.mark.parametrize("eps4", [0.0, 0.0171, 0.05])
def test_effective_eps4_of_an_analytic_crystal_is_its_eps4(eps4, rotation_degrees):
    """On ``tanh((R a(n) - r) / (sqrt 2 W0))`` (the Wulff radii along the symmetry
    directions) the estimator returns eps4 and R to the interpolation's error, which falls
    at high order: below 1e-5 at dx = 0.8 W0, below 1e-7 at 0.4."""
    R, L = 14.0, 24.0
    Q = fd3d.crystal_rotation(math.radians(rotation_degrees))
    for dx, tolerance in ((0.8, 1e-5), (0.4, 1e-7)):
        n = int(round(L / dx))
        grid = fd3d.Grid3(n, n, n, dx) if rotation_degrees == 0 else \
            fd3d.Grid3(2 * n, 2 * n, n, dx, (-L, -L, 0.0))  # a half box: z = 0 a mirror
        phi = cs.wulff_like_phi(grid.centres(), R, eps4, rotation=Q).reshape(grid.shape)
        fit = cs.effective_eps4(phi, grid.origin, dx, rotation=Q)
        assert fit["eps4"] == pytest.approx(eps4, abs=tolerance)
        assert fit["R"] == pytest.approx(R, abs=200 * tolerance)


def test_the_estimators_radii_are_the_wulff_shapes_along_the_symmetry_directions():
    """The Cahn-Hoffman vector of (KR1c), xi = grad(|p| a(p / |p|)), is parallel to n along
    <100>, <110>, <111> with |xi| = 1 + eps4, 1 - eps4, 1 - 5 eps4 / 3 (the factors the fit
    uses), by finite differences of the homogeneous extension."""
    eps4 = 0.05

    def gamma(p):
        return np.linalg.norm(p) * cs.cubic_a(p / np.linalg.norm(p), eps4)

    for key, directions in cs.symmetry_directions().items():
        for n in directions:
            xi = np.array([(gamma(n + 1e-6 * e) - gamma(n - 1e-6 * e)) / 2e-6
                           for e in np.eye(3)])
            assert xi == pytest.approx((1.0 + eps4 * cs.FAMILY_FACTORS[key]) * n, abs=1e-8)


def test_a_stopped_3d_run_resumes_to_the_uninterrupted_run_bit_for_bit(tmp_path, monkeypatch):
    """The grid3d stepper's state is what its checkpoint holds: stopped by a SIGTERM and
    resumed, the 3D run's records and final fields equal the uninterrupted run's."""
    from test_integrators import assert_stop_resumes

    overrides = [*OCTANT, "solver.laplacian=7", "t_end=12", "scene.velocity_window=4",
                 "scene.record_interval=1", "scene.radius=6", "output.checkpoint_every=5"]
    assert_stop_resumes(tmp_path, monkeypatch, "grid3d", overrides,
                        ["tip_phi0", "solid_area", "psi", "T"])


def equilibrium_eps4(laplacian: int, dx: float, eps4: float = 0.0, R0: float = 8.0,
                     length: float = 16.0, t_end: float = 300.0) -> float:
    """The effective eps4 of a crystal of R0 relaxed in a closed octant (the benchmark's
    run, benchmarks/fd3d_anisotropy.py, at half its size: stable since the octant's volume
    is below pi R0^4 / (4 d0))."""
    U0 = -2.0 * KarmaRappelParams(eps4=eps4, diffusivity=1.0).capillary_length / R0
    params = KarmaRappelParams(eps4=eps4, diffusivity=1.0, undercooling=U0)
    n = int(round(length / dx))
    grid = fd3d.Grid3(n, n, n, dx)
    phi0 = np.tanh((R0 - np.linalg.norm(grid.centres(), axis=1)) / math.sqrt(2.0))
    dt = 0.9 * fd3d.stable_dt(params, dx, laplacian)["dt_max"]
    state = fd3d.run(params, grid, phi0.reshape(grid.shape), np.full(grid.shape, U0), dt,
                     int(math.ceil(t_end / dt)), laplacian)
    return cs.effective_eps4(state.psi_interior, grid.origin, dx)["eps4"]


def test_the_19_point_grid_has_a_tenth_of_the_7_point_grids_spurious_anisotropy():
    """Without anisotropy (eps4 = 0) the continuum crystal is a sphere: at 0.8 W0 the 7-point
    grid's equilibrium shape bulges along <111> (a negative spurious eps4), and the
    19-point grid's, whose O(dx^2) error is direction-free, is a tenth of it or less."""
    coarse = equilibrium_eps4(7, 0.8)
    assert coarse < -1e-3
    assert abs(equilibrium_eps4(19, 0.8)) < 0.1 * abs(coarse)


@pytest.mark.slow
def test_the_grids_spurious_anisotropy_vanishes_at_second_order():
    """The 7-point grid's spurious eps4 falls at second order in dx (0.8 to 0.4 W0): it is
    the grid's, not the estimator's (the 0.4 W0 run is 32 times the 0.8 one's work)."""
    coarse, fine = equilibrium_eps4(7, 0.8), equilibrium_eps4(7, 0.4)
    assert math.log2(coarse / fine) == pytest.approx(2.0, abs=0.3)


@pytest.mark.parametrize("rho", [6.0, 10.0])
def test_the_tip_radius_of_an_exact_paraboloid_is_read_off_its_symmetry_plane(rho):
    """phi = tanh((x0 - x - (y^2 + z^2) / (2 rho)) / (sqrt 2 W0)) on the octant's cells
    (0.8 W0): the probe's parabola fit to the plane z = 0 returns rho within 1 %, as the
    2D fit does on its contour."""
    from types import SimpleNamespace

    from sphpf.scenes.kr_steady_tip3d import TipRadius

    grid = fd3d.Grid3(50, 50, 50, 0.8)
    z, y, x = np.meshgrid(grid.axis(2), grid.axis(1), grid.axis(0), indexing="ij")
    field = np.tanh((30.0 - x - (y**2 + z**2) / (2.0 * rho)) / math.sqrt(2.0))
    radius = TipRadius(depth=4.0)(SimpleNamespace(kind="grid3d", field=field, grid=grid))
    assert radius == pytest.approx(rho, rel=0.01)
