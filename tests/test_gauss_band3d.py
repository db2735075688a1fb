"""The Gauss band of a 3D mesh (``narrow_band.refinement=gauss`` on a 3D geometry, issue 30):
the tetrahedra's Gauss points integrate exactly to their degree, the shared rule (centroids
and vertices) to degree 2, the ghosts are the box's whole mirror group, the 3D cell grid
returns a superset of every ball, the 3D rows are exact on quadratics, a small crystal grows
to the 19-point grid's converged tip with three equal arms, Karma and Rappel's crystal to
the fine particles' tip, the transferred latent heat comes back exactly, a stopped run
resumes bit for bit, and what the 3D band does not take is refused naming its key."""

import numpy as np
import pytest
from conftest import composed
from scipy.spatial import cKDTree

from sphpf import ConfigError
from sphpf.discretization import gauss_band as gb
from sphpf.discretization import gauss_cloud as gc
from sphpf.geometry import meshing, solids
from sphpf.io import load
from sphpf.neighbors import CellGrid
from sphpf.particles import gauss_points
from sphpf.runner import run, validate
from sphpf.steppers import build, method_of
from sphpf.steppers.band_keys import band_kernel

# test_kobayashi_3d_particles.py's octant of side 0.4 to t = 0.015 (tanh seed of width
# 0.02) with T on the vertices of a mesh at 0.04 and psi on its tetrahedra's centroids and
# vertices (mean spacing 0.0217)
CASE = ["scene=seed", "geometry=octant", "geometry.length=0.4", "scene.width=0.02",
        "t_end=0.015", "output.every=30", "output.plot=false", "solver=sph_pfm",
        "particles=mesh", "particles.spacing=0.04", "kernel=mls_s4", "narrow_band=gauss",
        "narrow_band.coupling=shared", "narrow_band.gauss_degree=1"]
#: the 19-point grid's tip along x at t = 0.015, Richardson-extrapolated (second order;
#: tests/test_kobayashi_3d_particles.py)
GRID_LIMIT = 0.31220


@pytest.fixture(scope="module")
def box_mesh():
    domain = solids.box(length=1.0)
    return domain, meshing.mesh(domain, 0.25)


def box_integral(exponents, length=1.0) -> float:
    """The exact integral of x^a y^b z^c over the cube [0, length]^3."""
    return float(np.prod([length ** (e + 1) / (e + 1) for e in exponents]))


MONOMIALS = [(0, 0, 0), (1, 0, 0), (0, 2, 0), (1, 1, 0), (0, 1, 1), (2, 0, 0), (1, 1, 1),
             (2, 1, 0), (0, 0, 3)]


@pytest.mark.parametrize("degree", sorted(gc.GAUSS_DEGREES_3D))
def test_the_tetrahedra_gauss_points_integrate_to_their_degree(box_mesh, degree):
    _, mesh = box_mesh
    x, weights, cell = gauss_points(mesh, degree)
    assert len(x) == gc.GAUSS_DEGREES_3D[degree] * len(mesh.tetrahedra)
    assert np.all(weights > 0)
    for exponents in MONOMIALS:
        if sum(exponents) <= degree:
            value = weights @ np.prod(x ** np.array(exponents), axis=1)
            assert value == pytest.approx(box_integral(exponents), rel=1e-12, abs=1e-14)
    # each point inside its own tetrahedron: barycentric coordinates in (0, 1)
    corner = mesh.nodes[mesh.tetrahedra[cell]]
    lam = np.linalg.solve(np.transpose(corner[:, 1:] - corner[:, :1], (0, 2, 1)),
                          (x - corner[:, 0])[..., None])[..., 0]
    assert lam.min() > 0 and lam.sum(axis=1).max() < 1


def test_the_shared_rule_is_exact_on_quadratics(box_mesh):
    """Centroids at 4/5 of the tetrahedron's volume, each vertex a fifth of its lumped
    volume: the simplex's degree-2 rule (gauss_cloud.make_cloud)."""
    domain, mesh = box_mesh
    cloud = gc.make_cloud(mesh, domain, 1, 0.1, vertices=True)
    x, volume = cloud.x[:cloud.n], cloud.volume[:cloud.n]
    assert cloud.vertices == len(mesh.nodes)
    for exponents in MONOMIALS:
        value = volume @ np.prod(x ** np.array(exponents), axis=1)
        if sum(exponents) <= 2:
            assert value == pytest.approx(box_integral(exponents), rel=1e-12, abs=1e-14)
    assert cloud.spacing == pytest.approx(gc.mean_spacings(mesh, True)[1], rel=1e-12)
    assert gc.pick_degree(mesh, 1.05 * cloud.spacing, 5, True) == 1


def test_the_ghosts_are_the_box_mirror_group():
    """A point near a corner of the octant has its 7 images, one near an edge 3, one near a
    face 1; a vertex on a wall has none across it; each ghost is its parent mirrored across
    the walls it lies beyond."""
    domain = solids.octant(length=1.0)
    x = np.array([[0.05, 0.05, 0.05], [0.05, 0.5, 0.96], [0.5, 0.5, 0.02], [0.0, 0.5, 0.5],
                  [0.0, 0.03, 0.5], [0.5, 0.5, 0.5]])
    image, parent = gc.mirror_ghosts(x, domain, 0.1)
    assert np.bincount(parent, minlength=len(x)).tolist() == [7, 3, 1, 0, 1, 0]
    expected = {(-0.05, 0.05, 0.05), (0.05, -0.05, -0.05), (-0.05, -0.05, -0.05),
                (0.05, 0.5, 1.04), (-0.05, 0.5, 1.04), (0.0, -0.03, 0.5)}
    found = {tuple(np.round(p, 12)) for p in image}
    assert expected <= found
    assert len(found) == len(image)  # no image twice
    assert not domain.contains(image).any()
    with pytest.raises(ConfigError, match="geometry = 'sphere' is not allowed"):
        gc.mirror_ghosts(x, solids.sphere(), 0.1)


def test_the_3d_cell_grid_returns_a_superset_of_each_ball():
    rng = np.random.default_rng(3)
    points = rng.random((4000, 3))
    grid = CellGrid(points, 0.07)
    centres = rng.random((30, 3))
    near = grid.near(centres, 0.15)
    assert np.all(np.diff(near) > 0)
    inside = np.unique(np.concatenate(cKDTree(points).query_ball_point(centres, 0.15)))
    assert np.isin(inside, near).all()
    assert len(near) < len(points)


def test_the_3d_rows_are_exact_on_quadratics(box_mesh):
    """MLS-S4's gradient rows (Eq. 19) and the corrected Laplacian rows of interior points
    reproduce a quadratic's gradient and Laplacian."""
    domain, mesh = box_mesh
    cloud = gc.make_cloud(mesh, domain, 2, 0.4, vertices=True)
    config = composed(*CASE, base=())
    kernel = band_kernel(config)
    rows = gb.StencilRows(np.full(cloud.n, -1, dtype=np.int64))
    inner = np.flatnonzero(np.all(np.abs(cloud.x[:cloud.n] - 0.5) < 0.2, axis=1))[:40]
    assert gb.ensure_stencil_rows(rows, cloud, inner, kernel) == len(inner)

    def f(x):
        return 1.0 + x[:, 0] - 2 * x[:, 1] + 0.5 * x[:, 2] ** 2 + x[:, 0] * x[:, 1] - \
            0.3 * x[:, 1] * x[:, 2] + 0.7 * x[:, 0] ** 2

    values = f(cloud.x)
    r = rows.row_of[inner]
    mask = np.arange(rows.index.shape[1])[None, :] < rows.length[r][:, None]
    difference = np.where(mask, values[rows.index[r]] - values[inner][:, None], 0.0)
    x = cloud.x[inner]
    exact = np.column_stack([1.0 + x[:, 1] + 1.4 * x[:, 0], -2.0 + x[:, 0] - 0.3 * x[:, 2],
                             x[:, 2] - 0.3 * x[:, 1]])
    for axis, weights in enumerate((rows.dNdx, rows.dNdy, rows.dNdz)):
        np.testing.assert_allclose((difference * weights[r]).sum(axis=1), exact[:, axis],
                                   atol=1e-9)
    np.testing.assert_allclose((difference * rows.lap[r]).sum(axis=1), 2.4, rtol=1e-8)


@pytest.fixture(scope="module")
def shared_run(tmp_path_factory):
    return load(run(composed(*CASE, base=()), tmp_path_factory.mktemp("gauss3d") / "run"))


def test_a_small_crystal_reaches_the_grids_converged_tip(shared_run):
    """The tip within 2 % of the 19-point grid's Richardson limit (the lattice particles at
    0.02: -1.1 %), the three arms within 0.5 % of each other on the unstructured mesh, the
    band a part of the cloud."""
    ds = shared_run
    assert ds.attrs["band_refinement"] == "gauss" and ds.attrs["band_coupling"] == "shared"
    assert float(ds.t[-1]) == pytest.approx(0.015, abs=2e-4)
    tip = float(ds.tip_x[-1])
    assert tip == pytest.approx(GRID_LIMIT, rel=0.02)
    arms = np.array([float(ds[name][-1]) for name in ("tip_x", "tip_y", "tip_z")])
    assert arms.max() / arms.min() - 1 < 5e-3
    assert float(ds.tip_x[0]) == pytest.approx(0.1, abs=0.01)
    assert float(ds.tip_111[-1]) < float(ds.tip_110[-1]) < tip  # the cube's axes lead
    assert 0 < int(ds.band_particles[-1]) < ds.attrs["refinement_particles"]
    assert int(ds.band_rebuilds[-1]) >= 1
    assert 0.0 <= float(ds.psi_min[-1]) and float(ds.psi_max[-1]) <= 1.0 + 1e-6


def test_karma_rappel_on_the_gauss_band_follows_the_fine_particles(tmp_path):
    """Karma and Rappel's model on the 3D Gauss band (test_kr_particles_3d's case: a 5 W0
    seed in a 16 W0 octant to t = 10, psi on the centroids and vertices of a mesh at 1.0 W0,
    mean spacing 0.56 W0, U on the band): the tip and its velocity within 0.5 % and 1 % of
    every lattice particle at 0.4 W0 (measured -0.18 % and -0.24 %; the lattice band at
    0.4 / 0.8 W0: +0.011 % and +0.08 %)."""
    ds = load(run(composed("scene=kr_steady_tip", "geometry=octant", "geometry.length=16",
                           "scene.radius=5", "t_end=10", "scene.record_interval=1",
                           "scene.velocity_window=4", "output.plot=false", "solver=sph_pfm",
                           "particles=mesh", "particles.spacing=1.0", "kernel=mls_s4",
                           "narrow_band=gauss", "narrow_band.coupling=shared",
                           "narrow_band.gauss_degree=1", "narrow_band.fine_heat=true",
                           base=()), tmp_path / "run"))
    t, tip = ds.t.values, ds.tip_phi0.values
    assert ds.attrs["band_refinement"] == "gauss" and "coupling_lambda" in ds.attrs
    assert np.interp(10.0, t, tip) == pytest.approx(11.9436, rel=5e-3)
    velocity = (np.interp(10.0, t, tip) - np.interp(6.0, t, tip)) / 4.0
    assert velocity == pytest.approx(0.5338, rel=1e-2)
    assert float(ds.tip_phi0[0]) == pytest.approx(5.0, abs=0.05)  # the seed's radius
    assert -1.0 - 1e-4 < float(ds.phi_min[-1]) and float(ds.phi_max[-1]) < 1.0 + 1e-4
    assert np.isfinite(ds.tip_radius.values[-1]) and "phi_fine" in ds


def test_the_transferred_latent_heat_comes_back_exactly():
    """``coupling=transfer``: the domain particles receive the band's ``K sum_b V_b dpsi_b``
    to round-off through the transposed 3D Eq. 34 rows (each row sums to 1). (Over a run the
    particles' heat also drifts by their 3D mesh operator's own non-conservation, ``V^T L``
    not 0 at the walls: docs, The narrow band, "The Gauss band in 3D".)"""
    from sphpf.scenes.seed3d import problem

    config = validate(composed(*CASE, "narrow_band.coupling=transfer",
                               "narrow_band.gauss_degree=2", base=()))
    stepper = build(config, problem(config), True)
    solver = stepper.solver
    rows = stepper.transfer_rows
    active = solver.active
    sums = (rows.weight[rows.row_of[active]]).sum(axis=1)
    np.testing.assert_allclose(sums, 1.0, rtol=1e-13)
    solver.dpsi[:] = np.random.default_rng(5).random(len(active))
    T = np.zeros_like(solver.T)
    released = solver.deposit_latent_heat(T)
    assert released == pytest.approx(config.model.latent_heat * solver.band_volume[active]
                                     @ solver.dpsi, rel=1e-13)
    assert stepper.volume @ T[:stepper.n] == pytest.approx(released, rel=1e-12)


def test_a_stopped_run_resumes_bit_for_bit(tmp_path, monkeypatch):
    from test_integrators import assert_stop_resumes

    assert_stop_resumes(tmp_path, monkeypatch, "gauss_band3d",
                        [*CASE, "t_end=0.006", "output.every=10", "output.checkpoint_every=5",
                         "narrow_band.fine_heat=true"],
                        ["tip_x", "solid_volume", "band_rebuilds", "latent_released",
                         "heat_gained", "psi", "T"])


def test_a_cloud_that_would_not_fit_is_refused_before_it_is_built(monkeypatch):
    import sphpf.config
    from sphpf.scenes.seed3d import problem

    config = validate(composed(*CASE, base=()))
    monkeypatch.setattr(sphpf.config, "memory_limit", lambda: 2**20)  # 1 MiB
    with pytest.raises(ConfigError, match=r"narrow_band.gauss_degree = 1 is not allowed: it "
                                          r"makes about 6.\d+e\+03 particles"):
        build(config, problem(config), True)


def test_the_gauss_band_is_the_method_of_a_3d_gauss_run():
    config = composed(*CASE, base=())
    assert method_of(config, True) == "gauss_band3d"
    assert method_of(composed(*CASE, "narrow_band.refinement=lattice", base=()), True) == \
        "band3d"


@pytest.mark.parametrize("overrides, message", [
    (["particles=lattice"], r"particles = 'lattice' is not allowed: mesh"),
    (["narrow_band.gauss_degree=4"], r"narrow_band.gauss_degree = 4 is not allowed: 1, 2, 5, "
                                     r"6"),
    (["narrow_band.fine_heat_ring=tricubic"], r"narrow_band.fine_heat_ring = 'tricubic' is "
                                              r"not allowed"),
    (["model.mode=6"], r"model.mode = 6 is not allowed: 4"),
    (["narrow_band.fine_heat_rkl2=true"], r"narrow_band.fine_heat_rkl2 = True is not "
                                          r"allowed"),
])
def test_what_the_3d_gauss_band_does_not_take_is_refused_in_one_line(overrides, message):
    with pytest.raises(ConfigError, match=message) as refusal:
        validate(composed(*CASE, *overrides, base=()))
    assert "\n" not in str(refusal.value)
