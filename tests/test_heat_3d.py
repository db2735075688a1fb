"""The 3D core on exact solutions: ghost maps on planes and on the sphere, the heat
equation's exact modes in the box and the ball (through the same ``heat`` scene as in 2D),
peaks in 3D, and the one-line refusals of what 3D does not have yet."""

import numpy as np
import pytest
from conftest import composed

from sphpf import ConfigError
from sphpf.discretization.build import discretize
from sphpf.runner import validate
from sphpf.scenes import heat, peaks

MLS = ("kernel=mls_s4",)


def heat_run(*overrides):
    return heat.run(validate(composed("scene=heat", *overrides)))


def box_mode(x):
    return np.prod(np.cos(np.pi * x), axis=1)  # even across every face of [0, 1]^3


@pytest.mark.parametrize("ghosts", ["image", "mirror", "parent"])
def test_ghosts_on_the_box_faces_edges_and_corners(ghosts):
    config = validate(composed("scene=heat", "geometry=box", "particles.spacing=0.1", *MLS,
                               f"boundary.ghosts={ghosts}"))
    disc = discretize(config)
    x, g = disc.particles.x, disc.ghosts
    outside = disc.domain.signed_distance(g.x)
    assert (outside > 0).all()  # every ghost outside the box
    assert np.allclose(np.linalg.norm(g.normal, axis=1), 1.0)
    values = g.matrix @ box_mode(x)
    if ghosts == "image":  # lattice reflected across the faces, edges and corners: exact
        assert np.abs(values - box_mode(g.x)).max() < 1e-12
        # each of the 8 corners' outer octant is filled: the image of (0.1, 0.1, 0.1)
        assert np.isclose(g.x, [-0.1, -0.1, -0.1]).all(axis=1).any()
    elif ghosts == "mirror":  # MLS-S4 at the mirror points: the even extension to O(s^3)
        assert np.abs(values - box_mode(g.x)).max() < 0.01
        assert np.isclose(g.x, [-0.1, -0.1, -0.1]).all(axis=1).any()  # the corner fill
    else:  # one ghost per boundary particle along its (summed, unit) normal
        assert len(g.x) == int(disc.particles.is_boundary.sum())
        corner = np.flatnonzero(np.isclose(x[g.parent], 0.0).all(axis=1))
        assert np.allclose(g.normal[corner], -np.ones(3) / np.sqrt(3))


@pytest.mark.parametrize("geometry, spacing, radius, sign", [
    ("sphere", 0.2, 1.0, 1.0), ("box_with_sphere_hole", 0.1, 0.25, -1.0)])
def test_ghost_normals_on_the_sphere_and_into_the_cavity_are_exact(geometry, spacing, radius,
                                                                     sign):
    config = validate(composed("scene=heat", f"geometry={geometry}", "particles=mesh",
                               f"particles.spacing={spacing}", *MLS, "scene.initial=random"))
    disc = discretize(config)
    g, x = disc.ghosts, disc.particles.x
    parent = x[g.parent]
    on_ball = np.isclose(np.linalg.norm(parent, axis=1), radius)
    assert on_ball.sum() > 100
    radial = parent[on_ball] / radius
    assert np.allclose(g.normal[on_ball], sign * radial, atol=1e-12)  # a cavity's: into it
    assert (disc.domain.signed_distance(g.x) > 0).all()  # every ghost outside the domain
    # mirror ghosts of the cavity stop short of its centre (own_side drops the rest)
    assert np.linalg.norm(g.x[on_ball], axis=1).min() > 0.0


def test_the_sphere_mode_decays_at_its_exact_rate_on_mesh_particles():
    """j0(k r) with k R = 4.4934 (zero flux at r = R = 1), mirror ghosts, MLS-S4, mesh
    particles at 0.1, to t = 1 / k^2 at dt = auto: within 2 % of exp(-k^2 t)."""
    ds = heat_run("geometry=sphere", "particles=mesh", "particles.spacing=0.1", *MLS)
    assert heat.SPHERICAL_J1_ZERO == pytest.approx(4.4934, abs=1e-4)
    assert float(ds.decay_rate_exact) == pytest.approx(heat.SPHERICAL_J1_ZERO**2, rel=1e-12)
    assert abs(float(ds.amplitude_error)) < 0.02  # measured -0.0089
    assert float(ds.decay_rate_rayleigh) == pytest.approx(float(ds.decay_rate_exact), rel=0.02)
    assert float(ds.max_real_eigenvalue) < 1e-9  # no growing mode
    assert "z" in ds.coords and "normal_z" in ds


@pytest.mark.slow
def test_the_sphere_mode_with_near_flat_rbf_ge_and_its_refitted_rows():
    ds = heat_run("geometry=sphere", "particles=mesh", "particles.spacing=0.1", "kernel=rbf_ge")
    assert abs(float(ds.amplitude_error)) < 0.02  # measured +0.0128
    assert ds.attrs["refitted_rows"] > 0  # the 2D safeguard holds in 3D


@pytest.mark.parametrize("geometry, particles, spacing, width, rate", [
    ("box", "lattice", 0.1, None, 3 * np.pi**2), ("octant", "random", 0.1, None, 3 * np.pi**2),
    ("octant", "lattice", 0.05, 0.5, 9 * np.pi**2)])
def test_the_box_mode_decays_at_its_exact_rate(geometry, particles, spacing, width, rate):
    """cos(pi x / Lx) cos(pi y / Ly) cos(pi z / Lz), rate pi^2 (1/Lx^2 + 1/Ly^2 + 1/Lz^2):
    3 pi^2 on the unit cube, 9 pi^2 on the octant 1 x 0.5 x 0.5 (``geometry.width``); the
    operator's Rayleigh quotient within 1 % (the amplitude carries forward Euler's own error
    at 0.9 of the bound, ~ rate dt/2: the faster mode at half the spacing keeps it)."""
    extra = ("particles.relax=10",) if particles == "random" else ()
    extra += (f"geometry.width={width}",) if width is not None else ()
    ds = heat_run(f"geometry={geometry}", f"particles={particles}",
                  f"particles.spacing={spacing}", *MLS, *extra)
    assert float(ds.decay_rate_exact) == pytest.approx(rate, rel=1e-12)
    assert float(ds.decay_rate_rayleigh) == pytest.approx(rate, rel=0.01)
    assert abs(float(ds.amplitude_error)) < 0.04


def test_dt_auto_and_a_dt_above_the_3d_bound():
    ds = heat_run("geometry=box", "particles.spacing=0.1", *MLS, "steps=2")
    assert float(ds.dt) == pytest.approx(0.9 * float(ds.dt_bound), rel=1e-12)
    with pytest.raises(ConfigError, match="above the forward-Euler stability bound"):
        heat_run("geometry=box", "particles.spacing=0.1", *MLS, "dt=0.1")


def test_peaks_in_3d_on_the_cube_lattice():
    config = validate(composed("scene=peaks", "geometry=box", "particles.n=21", *MLS))
    ds = peaks.run(config)
    assert int(ds.n_particles) == 21**3
    assert int(ds.n_inner) == 13**3  # |x_k| <= 2 of [-3, 3]^3 at spacing 0.3: -1.8 .. 1.8
    assert float(ds.rel_error_gradient) < 0.03  # measured 0.0222 (order runs: benchmarks/)
    assert float(ds.rel_error_laplacian) < 0.02  # measured 0.0103
    assert float(ds.max_reproduction_error) < 1e-9


@pytest.mark.parametrize("overrides, key", [
    (("scene=multi_seed", "geometry=box"), "geometry = 'box' is not allowed: it is 3D"),
    (("scene=planar", "geometry=octant", "solver=fd"), "geometry = 'octant' is not allowed"),
    (("scene=heat", "geometry=sphere", "particles.spacing=1e-3"), "particles.spacing = 0.001"),
    (("scene=heat", "geometry=box_with_sphere_hole", "geometry.hole_radius=3"),
     "geometry.hole_radius=3.0: the hole must lie strictly inside"),
    (("scene=heat", "geometry=box", "+plot=particles"),
     "plot.particles = true is not allowed on a 3D geometry"),
    (("scene=heat", "geometry=box", "scene.initial=mode_sphere"),
     "it is the exact mode of geometry=sphere"),
    (("scene=peaks", "geometry=box", "particles.n=2000"), "particles.n = 2000"),
    (("scene=peaks", "geometry=box", "particles.n=11"), "at least 6 kernel.h"),
])
def test_hostile_3d_inputs_are_refused_in_one_line_naming_the_key(overrides, key):
    with pytest.raises(ConfigError, match=key.replace("(", r"\(").replace(".", r"\.")) as err:
        validate(composed(*overrides))
    assert "\n" not in str(err.value)


def test_unsigned_normals_are_refused_in_3d():
    config = validate(composed("scene=heat", "geometry=box", "particles.spacing=0.1",
                               "boundary.signed=false"))
    with pytest.raises(ConfigError, match="boundary.signed = False is not allowed"):
        discretize(config)


def test_a_3d_run_names_its_dimension_and_exports_to_meshio(tmp_path):
    import meshio

    from sphpf.export import export
    from sphpf.io import load
    from sphpf.runner import run

    config = validate(composed("scene=heat", "geometry=sphere", "particles=mesh",
                               "particles.spacing=0.25", *MLS, "scene.snapshots=2"))
    ds = load(run(config, tmp_path))
    assert ds.attrs["dimension"] == 3 and (tmp_path / "T_final.png").is_file()
    written = export(tmp_path)
    mesh = meshio.read(tmp_path / "export" / "snapshot_001.vtu")
    n = int(ds.n_particles)
    assert np.array_equal(mesh.points, np.column_stack([ds.x, ds.y, ds.z])[:n])
    assert np.array_equal(mesh.point_data["T"], ds.T.values[-1, :n])
    assert np.array_equal(mesh.cells_dict["tetra"], ds.tetrahedra.values)
    assert any(p.name == "snapshots.pvd" for p in written)


def test_the_7_point_fd_baseline_has_the_box_mode_as_an_exact_eigenvector():
    from sphpf.solvers.fd_heat3d import cell_centres, seven_point_laplacian

    x, dx = cell_centres(np.zeros(3), np.ones(3), 12)
    matrix = seven_point_laplacian(12, dx)
    eigenvalue = -3 * (2 - 2 * np.cos(np.pi * dx)) / dx**2  # -> -3 pi^2 at second order
    assert np.abs(matrix @ box_mode(x) - eigenvalue * box_mode(x)).max() < 1e-10
    assert eigenvalue == pytest.approx(-3 * np.pi**2, rel=1.1 * (np.pi * dx) ** 2 / 12)
    # a staircase cavity: closed faces, still symmetric with rows summing to zero
    fluid = np.linalg.norm(x - 0.5, axis=1) > 0.2
    cavity = seven_point_laplacian(12, dx, fluid)
    assert cavity.shape == (fluid.sum(),) * 2 and abs(cavity - cavity.T).max() == 0
    assert np.abs(cavity @ np.ones(fluid.sum())).max() < 1e-9


@pytest.mark.slow
def test_peaks_3d_mls_gradient_order_rises_towards_two():
    """benchmarks/results/peaks3d_orders.md: pairwise orders 1.24, 1.63, 1.80 (n = 21 to
    81); here n = 41 / 61."""
    errors = [float(peaks.run(validate(composed("scene=peaks", "geometry=box",
                                                f"particles.n={n}", *MLS))).rel_error_gradient)
              for n in (41, 61)]
    assert np.log(errors[0] / errors[1]) / np.log(60 / 40) > 1.55  # measured 1.63
