"""The Gauss band (``narrow_band.refinement=gauss``, paper section 3): its Gauss points cover
the mesh, its ghosts mirror the walls, its rows are exact where their family is and do not
depend on the batch that builds them, its sets are the lattice band's rules (against a brute
force search), the latent heat comes back exactly, its step bound holds on the active
operator, a run agrees with the lattice band at the same spacing, a stopped run resumes bit
for bit, a seed next to a cavity runs, and what it does not take is refused naming the key."""

import dataclasses
import os
import shutil
import signal

import numpy as np
import pytest
from conftest import composed, report_module

from sphpf import ConfigError
from sphpf.discretization import band_rows
from sphpf.discretization import gauss_band as gb
from sphpf.discretization import gauss_cloud as gc
from sphpf.discretization.band_marks import BandMarks, band_margin
from sphpf.geometry import meshing, shapes
from sphpf.integrators import ORDER, ssp_step
from sphpf.io import checkpoints, load, load_checkpoint, save_checkpoint
from sphpf.neighbors import CellGrid
from sphpf.particles import gauss_points
from sphpf.runner import RunInterrupted, run, validate
from sphpf.solvers.band import psi_dt_bound
from sphpf.solvers.band_kernels import DEPOSIT_CHUNKS, deposit_latent, interpolate_rows
from sphpf.steppers import METHODS
from sphpf.steppers.band_keys import band_kernel
from sphpf.steppers.gauss_band import GaussBandStepper

# a seed in a square of side 2 (its arms clear of the walls to t = 0.02): T on mesh
# vertices at 0.04, psi on the Gauss points of degree 2 (mean spacing 0.0151)
SMALL = ["scene=seed", "geometry=square", "geometry.length=2.0", "particles=mesh",
         "particles.spacing=0.04", "kernel=mls_s4", "t_end=0.02", "output.every=20",
         "output.plot=false"]
GAUSS = ["narrow_band=gauss"]


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    """One discretization cache for the module: the domain particles' spectrum once."""
    return str(tmp_path_factory.mktemp("cache"))


@pytest.fixture(scope="module")
def stepper(cache_dir):
    from sphpf.scenes.dendrite import problem

    config = validate(composed(*SMALL, *GAUSS, "cache.enabled=true",
                               f"cache.dir={cache_dir}"))
    return GaussBandStepper(config, problem(config))


def quadratic(x):
    return 1.0 + 2.0 * x[:, 0] - x[:, 1] + 0.5 * x[:, 0] ** 2 + x[:, 0] * x[:, 1] - \
        0.7 * x[:, 1] ** 2


def test_gauss_points_cover_the_mesh_and_ghosts_mirror_the_walls():
    domain = shapes.square(1.0)
    mesh = meshing.mesh(domain, 0.05)
    cloud = gc.make_cloud(mesh, domain, 2, 0.1)
    a, b, c = (mesh.nodes[mesh.triangles[:, k]] for k in range(3))
    u, v = b - a, c - a
    area = 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]).sum()
    assert cloud.volume[:cloud.n].sum() == pytest.approx(1.0, rel=1e-12)
    assert area == pytest.approx(1.0, rel=1e-12)
    assert cloud.spacing == pytest.approx(gc.mean_spacings(mesh)[2], rel=1e-12)
    ghosts = cloud.x[cloud.n:]
    parents = cloud.x[cloud.ghost_parent]
    assert len(ghosts) > 0 and not domain.contains(ghosts).any()
    # the image across a straight wall: as far outside as its parent is inside
    np.testing.assert_allclose(domain.distance_to_boundary(ghosts),
                               domain.distance_to_boundary(parents), rtol=1e-10)
    assert domain.distance_to_boundary(parents).max() < 0.1
    psi = np.arange(cloud.size, dtype=float)
    ghost_values = cloud.ghost_map() @ psi
    np.testing.assert_array_equal(ghost_values, cloud.ghost_parent.astype(float))


def test_the_shared_band_adds_the_vertices_with_a_rule_of_degree_two():
    """coupling=shared's cloud (the paper's shared domain particles, section 3): the Gauss
    points and then the mesh vertices, weighed 3/4 of the Gauss weight and 1/12 of each
    adjacent triangle: at degree 1 the triangle's exact rule of degree 2, so a quadratic
    integrates over the unit square to its exact integral 1 + 1 - 1/2 + 1/6 + 1/4 - 0.7/3
    (the centroids alone are of degree 1 and miss it); no ghost mirrors a wall vertex."""
    domain = shapes.square(1.0)
    mesh = meshing.mesh(domain, 0.05)
    exact = 1.0 + 1.0 - 0.5 + 0.5 / 3.0 + 0.25 - 0.7 / 3.0
    cloud = gc.make_cloud(mesh, domain, 1, 0.1, vertices=True)
    assert (cloud.n, cloud.vertices) == (len(mesh.triangles) + len(mesh.nodes), len(mesh.nodes))
    np.testing.assert_array_equal(cloud.x[cloud.vertex_start:cloud.n], mesh.nodes)
    points, volume = cloud.x[:cloud.n], cloud.volume[:cloud.n]
    assert volume.min() > 0 and volume @ quadratic(points) == pytest.approx(exact, rel=1e-13)
    centroids = gc.make_cloud(mesh, domain, 1, 0.1)
    n = centroids.n
    assert abs(centroids.volume[:n] @ quadratic(centroids.x[:n]) - exact) > 1e-6
    assert cloud.spacing == pytest.approx(np.sqrt(1.0 / cloud.n), rel=1e-12)
    assert cloud.spacing == pytest.approx(gc.mean_spacings(mesh, True)[1], rel=1e-12)
    wall = cloud.vertex_start + mesh.boundary_nodes
    assert len(wall) and not np.isin(cloud.ghost_parent, wall).any()
    assert domain.distance_to_boundary(cloud.x[cloud.n:]).min() > 0.1 * cloud.spacing


def test_ghosts_take_the_flux_reflected_across_the_wall():
    """Zero flux: psi even across a wall, the anisotropic flux F = (-a, b) odd in its normal
    component. On the square's straight walls a ghost beyond an x side flips a (F_x), one
    beyond a y side flips b (F_y), eps^2 stays; on the disk's curved wall F's component
    along the parent-to-ghost direction flips and the tangential one stays."""
    from sphpf.solvers.gauss_band import reflect_parent_rows, wall_reflection

    domain = shapes.square(1.0)
    cloud = gc.make_cloud(meshing.mesh(domain, 0.05), domain, 2, 0.1)
    ghosts = cloud.x[cloud.n:]
    beyond_x = (ghosts[:, 0] < 0) | (ghosts[:, 0] > 1)
    beyond_y = (ghosts[:, 1] < 0) | (ghosts[:, 1] > 1)
    assert beyond_x.any() and beyond_y.any() and not (beyond_x & beyond_y).any()
    coef = np.zeros((cloud.size, 3))
    coef[:cloud.n] = np.random.default_rng(0).normal(size=(cloud.n, 3))
    reflect_parent_rows(coef, cloud.ghost_ids, cloud.ghost_parent, wall_reflection(cloud))
    parent = coef[cloud.ghost_parent]
    sign_a, sign_b = np.where(beyond_x, -1.0, 1.0), np.where(beyond_y, -1.0, 1.0)
    np.testing.assert_allclose(coef[cloud.n:, 0], parent[:, 0], rtol=0, atol=0)
    np.testing.assert_allclose(coef[cloud.n:, 1], sign_a * parent[:, 1], atol=1e-12)
    np.testing.assert_allclose(coef[cloud.n:, 2], sign_b * parent[:, 2], atol=1e-12)

    disk = shapes.disk(1.0, (0.0, 0.0))
    cloud = gc.make_cloud(meshing.mesh(disk, 0.1), disk, 2, 0.2)
    coef = np.zeros((cloud.size, 3))
    coef[:cloud.n] = np.random.default_rng(1).normal(size=(cloud.n, 3))
    reflect_parent_rows(coef, cloud.ghost_ids, cloud.ghost_parent, wall_reflection(cloud))
    offset = cloud.x[cloud.n:] - cloud.x[cloud.ghost_parent]
    normal = offset / np.linalg.norm(offset, axis=1, keepdims=True)
    tangent = np.column_stack([-normal[:, 1], normal[:, 0]])
    flux_parent = np.column_stack([-coef[cloud.ghost_parent, 1], coef[cloud.ghost_parent, 2]])
    flux_ghost = np.column_stack([-coef[cloud.n:, 1], coef[cloud.n:, 2]])
    np.testing.assert_allclose((flux_ghost * normal).sum(1), -(flux_parent * normal).sum(1),
                               atol=1e-12)
    np.testing.assert_allclose((flux_ghost * tangent).sum(1), (flux_parent * tangent).sum(1),
                               atol=1e-12)


@pytest.mark.parametrize("degree,points", [(1, 1), (2, 3), (4, 6)])
def test_a_band_spacing_picks_the_degree_or_lists_them(degree, points):
    mesh = meshing.mesh(shapes.square(1.0), 0.05)
    spacings = gc.mean_spacings(mesh)
    assert gc.pick_degree(mesh, 1.05 * spacings[degree], 5) == degree
    assert gc.pick_degree(mesh, None, degree) == degree
    x, _, _ = gauss_points(mesh, degree)
    assert len(x) == points * len(mesh.triangles)
    shared = gc.mean_spacings(mesh, True)
    assert gc.pick_degree(mesh, 1.05 * shared[degree], 5, True) == degree
    with pytest.raises(ConfigError, match=r"narrow_band.spacing = 0.5 .*mean spacings"):
        gc.pick_degree(mesh, 0.5, 2)


def kernel_of(family, **overrides):
    config = composed(*SMALL, *GAUSS, f"narrow_band.kernel={family}")
    return dataclasses.replace(band_kernel(config), **overrides)


@pytest.mark.parametrize("family", ["mls_s4", "rbf_ge"])
def test_stencil_rows_are_exact_on_quadratics_and_the_same_in_any_batch(family):
    domain = shapes.square(1.0)
    cloud = gc.make_cloud(meshing.mesh(domain, 0.05), domain, 2, 0.15)
    kernel = kernel_of(family, degree=2)
    interior = np.flatnonzero(domain.distance_to_boundary(cloud.x[:cloud.n]) > 0.1)
    ids = interior[::7]
    one = gb.StencilRows(np.full(cloud.n, -1, dtype=np.int64))
    assert gb.ensure_stencil_rows(one, cloud, ids, kernel) == len(ids)
    assert gb.ensure_stencil_rows(one, cloud, ids, kernel) == 0  # cached by point id
    f = quadratic(cloud.x)
    r = one.row_of[ids]
    width = np.arange(one.index.shape[1])[None, :] < one.length[r][:, None]
    difference = np.where(width, f[one.index[r]] - f[ids][:, None], 0.0)
    x, y = cloud.x[ids, 0], cloud.x[ids, 1]
    gx = (difference * one.dNdx[r]).sum(axis=1)
    gy = (difference * one.dNdy[r]).sum(axis=1)
    lap = (difference * one.lap[r]).sum(axis=1)
    tol = 1e-6 if family == "mls_s4" else 2e-3  # RBF-GE: quadratic augmentation, near flat
    np.testing.assert_allclose(gx, 2.0 + x + y, atol=tol * 5)
    np.testing.assert_allclose(gy, -1.0 + x - 1.4 * y, atol=tol * 5)
    np.testing.assert_allclose(lap, 1.0 - 1.4, atol=tol * 50)
    # the same rows built in two other batches: equal bit for bit (a resume's premise)
    two = gb.StencilRows(np.full(cloud.n, -1, dtype=np.int64))
    gb.ensure_stencil_rows(two, cloud, ids[1::2], kernel)
    gb.ensure_stencil_rows(two, cloud, ids, kernel)
    s = two.row_of[ids]
    for name in ("index", "dNdx", "dNdy", "lap"):
        a, b = getattr(one, name)[r], getattr(two, name)[s]
        common = min(a.shape[1], b.shape[1])
        assert np.array_equal(a[:, :common], b[:, :common]), name
    assert np.array_equal(one.length[r], two.length[s])
    assert np.array_equal(one.gershgorin[r], two.gershgorin[s])


def test_band_sets_match_a_brute_force_search():
    domain = shapes.square(1.0)
    cloud = gc.make_cloud(meshing.mesh(domain, 0.05), domain, 2, 0.15)
    x = cloud.x[:cloud.n]
    radius = np.linalg.norm(x - 0.5, axis=1)
    psi = np.concatenate([0.5 * (1 - np.tanh((radius - 0.2) / 0.02)), np.zeros(cloud.size -
                                                                                 cloud.n)])
    psi[cloud.n:] = psi[cloud.ghost_parent]
    pairs = gb.crossing_pairs(cloud)
    interface = np.flatnonzero((psi[:cloud.n] > 1e-3) & (psi[:cloud.n] < 1 - 1e-3))
    solid = psi[:cloud.n] >= 0.5
    crossing = pairs[solid[pairs[:, 0]] != solid[pairs[:, 1]]].ravel()
    interface = np.union1d(interface, crossing)
    distance = np.linalg.norm(x[:, None, :] - x[None, interface, :], axis=2).min(axis=1)
    active = np.flatnonzero(distance <= 0.06)
    inactive = np.setdiff1d(np.arange(cloud.n), active)
    edge = np.linalg.norm(x[active, None, :] - x[None, inactive, :], axis=2).min(axis=1)
    edge[edge > 0.06 + 0.03] = np.inf  # beyond half_width + margin: not measured
    marks = BandMarks(cloud, 0.06, 0.03, 1e-3, pairs)
    for sets in (gb.band_sets(cloud, psi, 1e-3, pairs, 0.06, 0.03), marks.update(psi)[0]):
        assert np.array_equal(sets.active, active)
        assert np.array_equal(sets.watch, active[edge <= 0.03]) and len(sets.watch) > 10
        assert np.array_equal(sets.interface, interface)
    np.testing.assert_allclose(marks.edge_distances(active), edge, rtol=1e-12)


def test_rebuilt_bands_equal_a_search_over_the_whole_cloud(cache_dir):
    """After three rebuilds, whose searches ran over the cells near their points only: the
    sets equal those of a search over the whole cloud (one cell), and every cached stencil
    and Eq. 34 row equals the row built in one batch over all points, bit for bit; the step
    reads the cache's own arrays, not a copy of an earlier band's."""
    from sphpf.scenes.dendrite import problem

    config = validate(composed(*SMALL, *GAUSS, "cache.enabled=true", f"cache.dir={cache_dir}"))
    stepper = GaussBandStepper(config, problem(config))
    while len(stepper.rebuild_log["step"]) < 3:
        previous = stepper.sets.active  # the band before the step's rebuild, if it has one
        stepper.advance()
    cloud, whole = stepper.cloud, 10.0 * np.ptp(stepper.cloud.x)  # one cell holds them all
    sets = stepper.sets  # the third rebuild's, from psi as it is now
    scratch = gb.band_sets(cloud, stepper.solver.psi, config.narrow_band.tol, stepper.pairs,
                           *stepper.widths, previous, CellGrid(cloud.x[:cloud.n], whole))
    for name in ("active", "watch", "new", "interface"):
        assert np.array_equal(getattr(sets, name), getattr(scratch, name)), name
    # band_margin: the crossing's distance to the nearest inactive point, brute force (not
    # measured beyond half_width + margin: inf)
    x, psi = cloud.x[:cloud.n], stepper.solver.psi
    crossing = gb.interface_points(cloud, psi, 0.0, stepper.pairs, level=0.5)
    inactive = np.setdiff1d(np.arange(cloud.n), sets.active)
    edge = np.linalg.norm(x[crossing, None, :] - x[None, inactive, :], axis=2).min(axis=1)
    expected = edge.min() if edge.min() < sum(stepper.widths) else np.inf
    assert band_margin(cloud, psi, stepper.marks, stepper.pairs) == pytest.approx(
        expected, rel=1e-12)
    rows = stepper.rows
    built = np.flatnonzero(rows.row_of >= 0)
    assert len(built) > len(sets.active) and len(sets.new) > 0
    one = gb.StencilRows(np.full(cloud.n, -1, dtype=np.int64), grid=CellGrid(cloud.x, whole))
    gb.ensure_stencil_rows(one, cloud, built, stepper.kernel)
    r, s = rows.row_of[built], one.row_of[built]
    for name in ("index", "dNdx", "dNdy", "lap"):
        a, b = getattr(rows, name)[r], getattr(one, name)[s]
        common = min(a.shape[1], b.shape[1])
        assert np.array_equal(a[:, :common], b[:, :common]), name
        assert not a[:, common:].any() and not b[:, common:].any(), name
    for name in ("length", "gershgorin", "gamma"):
        assert np.array_equal(getattr(rows, name)[r], getattr(one, name)[s], equal_nan=True), name
    assert np.array_equal(gb.coefficient_set(cloud, rows, sets.active), sets.coefficient)
    disc, transfer = stepper.disc, stepper.transfer_rows
    points = np.vstack([disc.particles.x, disc.ghosts.x])
    volume = np.concatenate([disc.particles.volume, disc.particles.volume[disc.ghosts.parent]])
    full = band_rows.TransferRows(np.full(cloud.size, -1, dtype=np.int64))
    ids = np.flatnonzero(transfer.row_of >= 0)
    band_rows.ensure_rows(full, cloud, ids, disc.particles.x, points, disc.ops.ghost_map(),
                          volume, disc.particles.spacing)  # no grid: over all points
    for name in ("index", "weight"):
        a, b = getattr(transfer, name)[transfer.row_of[ids]], getattr(full, name)[full.row_of[ids]]
        assert a.shape == b.shape and np.array_equal(a, b), name
    solver_rows = stepper.solver.stencil_rows
    assert solver_rows[1] is rows.index and solver_rows[5] is rows.lap


def test_latent_heat_returns_to_the_domain_exactly(stepper):
    """sum_d V_d dT_d = K sum_b V_b dpsi_b to round-off over the Gauss weights."""
    disc, cloud, active = stepper.disc, stepper.cloud, stepper.sets.active
    rows = stepper.transfer_rows
    n = len(disc.particles)
    dpsi = np.random.default_rng(0).uniform(-0.2, 1.0, len(active))
    dT = np.zeros(n)
    K = 1.8
    deposited = deposit_latent(dpsi, active, rows.row_of, rows.index, rows.weight, K,
                               cloud.volume, 1.0 / disc.particles.volume, dT,
                               np.zeros((DEPOSIT_CHUNKS, n)))
    released = K * cloud.volume[active] @ dpsi
    assert abs(disc.particles.volume @ dT - released) < 1e-13 * abs(released)
    assert deposited == pytest.approx(released, rel=1e-13)
    # Eq. 34 with the same rows is exact on a linear temperature
    T = disc.particles.x @ np.array([0.3, -0.7]) + 1.0
    out = np.empty(len(active))
    interpolate_rows(T, active, rows.row_of, rows.index, rows.weight, out)
    assert np.abs(out - (cloud.x[active] @ np.array([0.3, -0.7]) + 1.0)).max() < 1e-8


def test_the_step_bound_holds_on_the_active_operator(stepper):
    """The active points' Laplacian assembled independently (dense, from the rows: ghosts
    as their parents, the inactive points' columns dropped): its spectral radius within the
    rho the step is chosen under, and within every row's Gershgorin measure."""
    rows, cloud, active = stepper.rows, stepper.cloud, stepper.sets.active
    position = {point: k for k, point in enumerate(active)}
    L = np.zeros((len(active), len(active)))
    for k, point in enumerate(active):
        r = rows.row_of[point]
        for m in range(rows.length[r]):
            j = int(cloud.parent_of(np.array([rows.index[r, m]]))[0])
            L[k, k] -= rows.lap[r, m]
            if j in position:
                L[k, position[j]] += rows.lap[r, m]
    radius = np.abs(np.linalg.eigvals(L)).max()
    assert radius <= stepper.rho <= 1.1 * radius * (1 + 1e-9)
    assert radius <= rows.gershgorin[rows.row_of[active]].max()
    assert stepper.solver.dt_psi <= 0.9 * psi_dt_bound(2.0 / stepper.rho, stepper.params) * \
        (1 + 1e-12)


def test_a_rebuilt_band_s_warm_started_radius_is_its_cold_one(cache_dir):
    """A rebuilt band's radius as the rebuild measures it (ARPACK from the band before's
    dominant Ritz vector, a random part on the new points) against ARPACK's cold start
    (spectral_radius: random vector, LARGEST_K Ritz values) and the dense spectrum: within
    1e-3 of each, and no further below the dense radius than the cold one is, plus 1e-4."""
    from sphpf.scenes.dendrite import problem
    from sphpf.stability import spectral_radius

    config = validate(composed(*SMALL, *GAUSS, "cache.enabled=true", f"cache.dir={cache_dir}"))
    stepper = GaussBandStepper(config, problem(config))
    while len(stepper.rebuild_log["step"]) < 2:
        before = (stepper.radii.ids, stepper.radii.vector)
        stepper.advance()
    sets, operator = stepper.sets, gb.active_operator(stepper.cloud, stepper.rows,
                                                      stepper.sets.active)
    stepper.radii.ids, stepper.radii.vector = before  # the second rebuild's start
    start = stepper.radii.start(sets.active)
    new = np.isin(sets.active, sets.new)
    kept = np.isin(sets.active, before[0])
    assert new.any() and np.array_equal(new, ~kept)
    warm = stepper._radius()
    assert np.array_equal(stepper.radii.ids, sets.active)
    assert np.all(np.isfinite(stepper.radii.vector))
    cold = spectral_radius(operator)
    dense = np.abs(np.linalg.eigvals(operator.toarray())).max()
    assert abs(warm / cold - 1) < 1e-3 and abs(warm / dense - 1) < 1e-3
    assert warm >= cold - 1e-4 * dense
    assert np.abs(start[~new]).max() > 0  # the vector before lives on the kept points


def test_a_larger_radius_sub_cycles_psi_within_the_same_step(stepper):
    solver = stepper.solver
    saved = stepper.rho, solver.substeps, solver.dt_psi, solver.dt
    try:
        stepper._keep_bound(3.0 * stepper.rho)
        assert solver.dt == saved[3]  # the clock's step is untouched
        assert solver.substeps > saved[1]
        assert solver.dt_psi * solver.substeps == pytest.approx(solver.dt, rel=1e-15)
        assert solver.dt_psi <= 0.9 * psi_dt_bound(2.0 / stepper.rho, stepper.params)
    finally:
        stepper.rho, solver.substeps, solver.dt_psi = saved[:3]


@pytest.fixture(scope="module")
def runs(tmp_path_factory, cache_dir):
    """A Gauss band run and a lattice band run at the Gauss points' mean spacing."""
    cache = ["cache.enabled=true", f"cache.dir={cache_dir}"]
    tanh = "scene.width=0.0282843"  # a resolved seed: no staircase of the first sampling
    gauss = load(run(composed(*SMALL, *GAUSS, *cache, tanh), tmp_path_factory.mktemp("g")))
    lattice = load(run(composed(*SMALL, *cache, tanh, "narrow_band=on",
                                "narrow_band.kernel=mls_s4", "narrow_band.spacing=0.0151",
                                "narrow_band.stencil=isotropic"),
                       tmp_path_factory.mktemp("l")))
    return gauss, lattice


def test_the_report_sets_the_gauss_band_beside_the_lattice_band(tmp_path, cache_dir):
    """reports/narrow_band.py over a lattice band sweep and a Gauss band sweep: the side by
    side table's Gauss row (its tip against the reference, its 45 vs 0 difference, its loop
    seconds over the lattice band's), the Gauss band's own rebuild fit and its Fig. 24."""
    # a disk of radius 1 (SMALL's square would end the tip rays at 45 degrees in a corner)
    small = [*SMALL[:1], "geometry=disk", "geometry.radius=1.0", "geometry.centre=[1.0,1.0]",
             *SMALL[3:], "cache.enabled=true", f"cache.dir={cache_dir}", "output.snapshots=2"]
    lattice = load(run(composed(*small, "narrow_band=on", "narrow_band.spacing=0.02"),
                       tmp_path / "lattice" / "0"))
    gauss = [load(run(composed(*small, *GAUSS, f"model.theta0={angle}"),
                      tmp_path / "gauss" / str(k))) for k, angle in enumerate((0, 45))]
    out = report_module("narrow_band").main(
        [str(tmp_path / "lattice"), str(tmp_path / "gauss")], [], reference=1.0,
        out=str(tmp_path / "report"), times=(0.02,))
    text = out.read_text()

    def tip(ds):
        return float(np.interp(0.02, ds.t.values, ds.tip_distance.values))

    assert "## Lattice and Gauss bands side by side" in text
    gauss_rows = [line for line in text.splitlines() if line.startswith("| gauss ")]
    lattice_rows = [line for line in text.splitlines() if line.startswith("| lattice ")]
    assert len(gauss_rows) == 1 and len(lattice_rows) == 1
    row = gauss_rows[0]
    assert f"{tip(gauss[0]):.4f}" in row and f"{100 * (tip(gauss[0]) - 1):+.2f} %" in row
    assert f"{100 * (tip(gauss[1]) / tip(gauss[0]) - 1):+.2f} %" in row
    assert f"{int(gauss[0].band_particles.max())}" in row
    ratio = gauss[0].attrs["loop_seconds"] / lattice.attrs["loop_seconds"]
    assert f"({ratio:.2f}x)" in text
    rebuilds = int(gauss[0].band_rebuilds[-1] + gauss[1].band_rebuilds[-1])
    own = text.split("## Rebuild cost against nodes added (Gauss band)")[1]
    assert own.split("##")[0].count(f"Least squares over all {rebuilds} rebuilds") == 1
    assert (out.parent / "narrow_band_fig24.png").exists()
    assert (out.parent / "narrow_band_fig24_gauss.png").exists()
    assert "narrow_band_fig24_gauss.png" in text


def test_a_gauss_band_run_agrees_with_the_lattice_band(runs):
    gauss, lattice = runs
    assert gauss.attrs["band_refinement"] == "gauss"
    assert gauss.band_rebuilds.values[-1] >= 3
    # measured at t = 0.02 against the isotropic lattice band at the same spacing and about
    # the same psi step (1.08e-4 against 1.13e-4): tip -0.89 %, solid fraction -1.4 % (the
    # lattice band's own from 0.0151 to 0.0075: +1.1 % and +1.9 %; halving both psi steps
    # moves each by +0.7 %)
    tip, tip_lattice = gauss.tip_distance.values[-1], lattice.tip_distance.values[-1]
    assert tip == pytest.approx(tip_lattice, rel=1.2e-2)
    assert gauss.solid_fraction.values[-1] == pytest.approx(lattice.solid_fraction.values[-1],
                                                            rel=2e-2)
    assert gauss.band_margin.values.min() > 0.05


def test_the_gauss_band_releases_exactly_the_latent_heat_it_books(runs):
    gauss, _ = runs
    released = gauss.latent_released.values
    gained = 1.8 * (gauss.band_solid.values - gauss.band_solid.values[0])
    assert released[-1] > 0.1
    assert np.abs(released - gained).max() < 1e-12 * released[-1]
    # the domain particles received it, up to the heat operator's drift (7e-8 measured)
    assert abs(gauss.heat_gained.values[-1] - released[-1]) < 1e-5 * released[-1]


def test_the_shared_coupling_gives_each_domain_particle_its_own_latent_heat(tmp_path,
                                                                           cache_dir):
    """coupling=shared (the paper's shared domain particles, section 3): the mesh vertices
    are band points, and a domain particle's psi is its own band value (no re-interpolation:
    at each band vertex of the last snapshot, exactly); the heat the domain particles gain is
    K sum_d V_d (psi_d(t) - psi_d(0)) (telescoping Eq. 38 at each particle), up to the heat
    operator's drift."""
    ds = load(run(composed(*SMALL, *GAUSS, "narrow_band.coupling=shared", "cache.enabled=true",
                           f"cache.dir={cache_dir}", "output.snapshots=2"), tmp_path))
    assert ds.attrs["band_coupling"] == "shared"
    assert ds.attrs["band_vertices"] == ds.sizes["node"]
    own = 1.8 * ds.volume.values @ (ds.psi.values[-1] - ds.psi.values[0])
    assert own > 0.1 and ds.t_snapshot.values[0] == 0.0
    assert ds.heat_gained.values[-1] == pytest.approx(own, rel=1e-5)
    last = slice(int(ds.band_start.values[-1]),
                 int(ds.band_start.values[-1] + ds.band_count.values[-1]))
    band = dict(zip(zip(ds.band_x.values[last], ds.band_y.values[last], strict=True),
                    ds.band_psi.values[last], strict=True))
    mine = dict(zip(zip(ds.x.values, ds.y.values, strict=True), ds.psi.values[-1],
                    strict=True))
    shared = [key for key in mine if key in band]
    assert len(shared) > 100 and all(mine[key] == band[key] for key in shared)
    assert any(0.1 < mine[key] < 0.9 for key in shared)


@pytest.fixture(scope="module")
def shared_stepper(cache_dir):
    from sphpf.scenes.dendrite import problem

    config = validate(composed(*SMALL, *GAUSS, "narrow_band.coupling=shared",
                               "solver.integrator=ssprk3", "scene.width=0.0282843",
                               "cache.enabled=true",
                               f"cache.dir={cache_dir}"))
    return GaussBandStepper(config, problem(config))


def test_ssp_steps_on_the_gauss_band_are_of_their_order(shared_stepper):
    """solver.integrator on the shared band: from one start, 8, 16 and 32 steps of dt, dt/2,
    dt/4 (dt the band's bound as an SSP run takes it, each stage one Euler step of psi and T,
    one band: no rebuild falls due) against ssprk3 at dt/16; psi at
    the active points and T on the domain particles converge at each method's order, within
    0.25 (on the degree-1 shared band of this box: 0.99 / 1.0, 2.09 / 2.12, 3.08 / 3.20 for
    psi / T, measured). A blend that left the shared particles' psi at the last stage's would
    lose a stage's latent heat at every step (there T's error stayed 0.47 at every dt,
    measured); the heat balance below telescopes Eq. 38 over the steps."""
    stepper = shared_stepper
    solver = stepper.solver
    assert solver.substeps == 1  # whole stages: psi not sub-cycled within one
    start = {key: np.array(value, copy=True) for key, value in solver.state().items()}
    dt = solver.dt

    def integrate(name, refine):
        solver.restore({key: value.copy() for key, value in start.items()})
        stepper.stages.set_dt(dt / refine)
        for _ in range(8 * refine):
            ssp_step(name, stepper.stages)
        assert not solver.needs_rebuild()
        return solver.psi[stepper.sets.active].copy(), solver.T[:stepper.n].copy()

    try:
        reference = integrate("ssprk3", 16)
        volume = stepper.volume
        psi_d0 = solver.psi_to_domain @ start["psi"]
        gained = volume @ (reference[1] - start["T"][:stepper.n])
        assert gained == pytest.approx(
            1.8 * volume @ (solver.psi_to_domain @ solver.psi - psi_d0), rel=1e-6)
        for name, order in ORDER.items():
            errors = np.array([[np.abs(a - b).max() for a, b in zip(
                integrate(name, refine), reference, strict=True)] for refine in (1, 2, 4)])
            observed = np.log2(errors[1] / errors[2])
            assert np.all(np.abs(observed - order) < 0.25), (name, errors)
    finally:
        solver.restore(start)
        stepper.stages.set_dt(dt)


def test_u_on_the_gauss_band_steps_the_heat_equation_on_the_rows(cache_dir):
    """narrow_band.fine_heat on the Gauss band: U starts from the domain particles' T by
    Eq. 34 on the active points and the ring, its substeps are under the band's heat bound
    2 / (rho D), and one substep is Eq. 38 by each point's own Laplacian row (exact on a
    quadratic) with the psi step's latent heat at the point itself."""
    from sphpf.scenes.dendrite import problem

    config = validate(composed(*SMALL, *GAUSS, "narrow_band.coupling=shared",
                               "narrow_band.fine_heat=true", "cache.enabled=true",
                               f"cache.dir={cache_dir}"))
    stepper = GaussBandStepper(config, problem(config))
    solver, cloud = stepper.solver, stepper.cloud
    assert stepper.attrs()["fine_heat"] == "on" and solver.fine_substeps >= 1
    assert solver.dt_psi / solver.fine_substeps <= 0.9 * 2.0 / stepper.rho * (1 + 1e-12)
    assert np.abs(solver.U_fine[stepper.sets.coefficient] - stepper.T0).max() < 1e-12
    active = stepper.sets.active
    # a point new to the band: Eq. 34's rows (MLS-S4, shared vertices their own T) carry a
    # linear T on the domain particles to the Gauss points exactly
    solver.T[:stepper.n] = 0.3 + 0.5 * stepper.x[:, 0] - 0.2 * stepper.x[:, 1]
    solver.seed_fine(active)
    linear = 0.3 + 0.5 * cloud.x[active, 0] - 0.2 * cloud.x[active, 1]
    assert np.abs(solver.U_fine[active] - linear).max() < 1e-10
    U = quadratic(cloud.x)
    solver.U_fine[:] = U
    dpsi = np.random.default_rng(1).uniform(0.0, 0.1, len(active))
    substeps, solver.fine_substeps = solver.fine_substeps, 1
    try:
        solver._step_fine_heat(dpsi)
    finally:
        solver.fine_substeps = substeps
    laplacian = 2.0 * 0.5 - 2.0 * 0.7
    expected = U[active] + solver.dt_psi * laplacian + 1.8 * dpsi
    assert np.abs(solver.U_fine[active] - expected).max() < 1e-8


STOP_AT = 33  # between the rebuilds at steps 25 and 49, and between checkpoints


@pytest.mark.parametrize("coupling", [[], ["narrow_band.coupling=shared"],
                                      ["narrow_band.coupling=shared",
                                       "narrow_band.fine_heat=true"]])
def test_a_stopped_gauss_band_run_resumes_bit_for_bit(tmp_path, monkeypatch, cache_dir,
                                                      coupling):
    overrides = [*SMALL, *GAUSS, *coupling, "steps=70", "output.every=10",
                 "output.checkpoint_every=10", "cache.enabled=true", f"cache.dir={cache_dir}"]
    reference = load(run(composed(*overrides), tmp_path / "reference"))
    cls = METHODS["gauss_band"]
    advance = cls.advance

    def advance_then_stop(self, *args):
        advance(self, *args)
        if self.steps == STOP_AT:
            os.kill(os.getpid(), signal.SIGTERM)

    with monkeypatch.context() as patch:
        patch.setattr(cls, "advance", advance_then_stop)
        with pytest.raises(RunInterrupted, match=f"interrupted at step {STOP_AT} "):
            run(composed(*overrides), tmp_path / "stopped")
    # a checkpoint of the sets as an older sphpf kept them (no interface points) is refused
    shutil.copytree(tmp_path / "stopped", tmp_path / "older")
    newest = checkpoints(tmp_path / "older")[-1]
    arrays, attrs = load_checkpoint(newest)
    save_checkpoint(newest, {k: v for k, v in arrays.items() if k != "gauss.interface"}, attrs)
    with pytest.raises(ConfigError, match=r"holds no gauss.interface \(a Gauss band "
                                          r"checkpoint of an older sphpf\)"):
        run(composed(*overrides, "resume=true"), tmp_path / "older")
    resumed = load(run(composed(*overrides, "resume=true"), tmp_path / "stopped"))
    assert resumed.attrs["resumed_from_step"] == STOP_AT
    rebuilds = reference.rebuild_step.values
    assert (rebuilds < STOP_AT).any() and (rebuilds > STOP_AT).any()
    for name in [*reference.data_vars, *reference.coords]:
        if name in ("elapsed", "rebuild_seconds"):
            continue
        a, b = reference[name].values, resumed[name].values
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), name
    for key in ("steps", "band_dt_psi", "band_substeps", "band_stencil_rows"):
        assert reference.attrs[key] == resumed.attrs[key], key


def test_a_seed_next_to_the_cavity_runs(tmp_path):
    """square_with_hole, the seed 0.05 from the hole: band points read ghosts inside the
    hole, psi stays in range, the latent heat balance holds."""
    ds = load(run(composed(
        "scene=seed", "geometry=square_with_hole", "geometry.length=2.0",
        "geometry.hole_radius=0.3", "scene.centre=[1.0,1.45]", "particles=mesh",
        "particles.spacing=0.04", "kernel=mls_s4", "t_end=0.01", "output.every=20",
        "output.plot=false", *GAUSS), tmp_path))
    assert ds.attrs["status"] == "completed"
    assert ds.attrs["refinement_ghosts"] > 0
    assert ds.wall_gap.values[0] > 0.04 and ds.wall_gap.values[-1] < 0.01  # at the wall
    assert -0.1 < ds.psi_min.values.min() and ds.psi_max.values.max() < 1.1
    released = ds.latent_released.values
    gained = 1.8 * (ds.band_solid.values - ds.band_solid.values[0])
    assert np.abs(released - gained).max() < 1e-12 * released[-1]


@pytest.mark.parametrize("override,key", [
    ("narrow_band.fine_heat=true narrow_band.fine_heat_rkl2=true", "narrow_band.fine_heat_rkl2"),
    ("narrow_band.stencil=isotropic", "narrow_band.stencil"),
    ("dt=0.0001", "dt"),
    ("solver.integrator=ssprk2 dt=adaptive", "dt"),
    ("particles=lattice", "particles"),
    ("narrow_band.gauss_degree=3", "narrow_band.gauss_degree"),
    ("narrow_band.coupling=nearest", "narrow_band.coupling")])
def test_what_the_gauss_band_does_not_take_is_refused_naming_the_key(override, key):
    with pytest.raises(ConfigError, match=f"^{key} = .*refinement=gauss|^{key} = "):
        validate(composed(*SMALL, *GAUSS, *override.split()))


def test_the_shared_coupling_is_refused_on_the_lattice_band():
    with pytest.raises(ConfigError, match="^narrow_band.coupling = 'shared' is not allowed"):
        validate(composed(*SMALL, "narrow_band=on", "narrow_band.coupling=shared"))


def test_karma_rappel_is_refused_on_the_gauss_band():
    with pytest.raises(ConfigError, match="^model = 'karma_rappel' is not allowed"):
        validate(composed("scene=pfhub_bm3", "narrow_band=on", "narrow_band.refinement=gauss",
                          "particles=mesh"))


def test_a_band_spacing_no_degree_has_is_refused_before_a_step(tmp_path):
    with pytest.raises(ConfigError, match="narrow_band.spacing = 0.02 .* mean spacings"):
        run(composed(*SMALL, *GAUSS, "narrow_band.spacing=0.02"), tmp_path)


def test_band_rows_take_the_cloud_as_the_lattice_does(stepper):
    """Eq. 34's row cache is keyed by cloud id (the lattice's code, a duck-typed cloud)."""
    rows, transfer = band_rows.transfer_rows(stepper.cloud, stepper.disc)
    ids = stepper.sets.active[:50]
    assert transfer(ids) == 50 and transfer(ids) == 0
    assert np.allclose(rows.weight[rows.row_of[ids]].sum(axis=1), 1.0, rtol=1e-14)


ORIENTATION = ["geometry.radius=1.5", "geometry.centre=[1.5,1.5]", "t_end=0.1",
               "scene.width=0.0282843", "output.plot=false", "output.every=100"]


def tips_at_0_and_45(tmp_path, *overrides) -> list[float]:
    """tip(0.1) at theta0 = 0 and 45 (tanh seed, disk of radius 1.5)."""
    tips = []
    for angle in (0, 45):
        where = tmp_path / f"{'-'.join(overrides)}-{angle}"
        ds = load(run(composed(*ORIENTATION, *overrides, f"model.theta0={angle}", base=()),
                      where))
        tips.append(float(ds.tip_distance.values[-1]))
    return tips


def test_the_gauss_band_grows_the_same_tip_at_45_degrees(tmp_path):
    """The model is isotropic but for its own anisotropy, which turns with theta0: the tip at
    theta0 = 45 equals the tip at 0 (tanh seed, disk of radius 1.5, t = 0.1). Measured:
    +0.11 % on the Gauss band, -1.08 % on the lattice band's plain MLS-S4 stencil (the
    lattice's axes), which this test tells apart."""
    gauss = tips_at_0_and_45(tmp_path, *GAUSS)
    lattice = tips_at_0_and_45(tmp_path, "narrow_band=on", "narrow_band.kernel=mls_s4",
                               "narrow_band.spacing=0.02")
    assert abs(gauss[1] / gauss[0] - 1) < 2.5e-3
    assert abs(lattice[1] / lattice[0] - 1) > 5e-3


@pytest.mark.slow
def test_the_gauss_band_of_rbf_phs_rows_grows_the_same_tip_at_45_degrees(tmp_path):
    """The same with the band's rows RBF-PHS's (``narrow_band.kernel=rbf_phs``: r^3, degree
    3; 3,061 steps to t = 0.2 on the default job, the slowest band): measured +0.165 %."""
    phs = tips_at_0_and_45(tmp_path, *GAUSS, "narrow_band.kernel=rbf_phs")
    assert abs(phs[1] / phs[0] - 1) < 2.5e-3
