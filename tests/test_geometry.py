"""Domains, gmsh meshes, particle distributions and Gauss points, against independent truths."""

import numpy as np
import pytest
from conftest import DISTRIBUTION_ARGS, SPACING
from conftest import build_distribution as build
from matplotlib.path import Path as MplPath

from sphpf import particles
from sphpf.geometry import GEOMETRIES, dimension, meshing, shapes
from sphpf.geometry.domain import Mesh


def circular_segment_area(chord: np.ndarray, radius: float) -> np.ndarray:
    """Area between a chord of a circle and its arc: r^2 / 2 (theta - sin theta)."""
    theta = 2 * np.arcsin(chord / (2 * radius))
    return 0.5 * radius**2 * (theta - np.sin(theta))


def triangle_integral(vertices: np.ndarray, a: int, b: int, points: int = 8) -> np.ndarray:
    """Exact integral of x^a y^b over each triangle by a collapsed (Duffy) Gauss product rule.

    The Duffy map (u, v) -> (u, v (1 - u)) turns the reference triangle into the unit square
    with Jacobian (1 - u); the integrand is a polynomial of degree <= a + b + 1 per variable,
    which ``points`` Gauss-Legendre points per direction integrate exactly when
    2 * points - 1 >= a + b + 1. Independent of gmsh's triangle rules.
    """
    g, w = np.polynomial.legendre.leggauss(points)
    g, w = 0.5 * (g + 1), 0.5 * w
    u, v = np.meshgrid(g, g, indexing="ij")
    weight = np.outer(w, w) * (1 - u)
    r, s = u.ravel(), (v * (1 - u)).ravel()
    p0, p1, p2 = vertices[:, 0], vertices[:, 1], vertices[:, 2]
    x = (
        p0[:, None, :]
        + r[None, :, None] * (p1 - p0)[:, None, :]
        + s[None, :, None] * (p2 - p0)[:, None, :]
    )
    det = np.abs(
        np.cross(np.c_[p1 - p0, np.zeros(len(p0))], np.c_[p2 - p0, np.zeros(len(p0))])[:, 2]
    )
    return det * np.sum(weight.ravel()[None, :] * x[:, :, 0] ** a * x[:, :, 1] ** b, axis=1)


# --------------------------------------------------------------------------- domains


@pytest.mark.parametrize("name", sorted(n for n in GEOMETRIES if dimension(n) < 3))
def test_loops_are_oriented_and_close_the_area(name):
    domain = GEOMETRIES[name]()
    if domain.dim == 1:
        assert domain.loops == () and domain.area == 50.0
        return
    areas = [loop.signed_area for loop in domain.loops]
    assert areas[0] > 0 and all(a < 0 for a in areas[1:])  # outer CCW, holes CW
    # The fine polylines enclose the exact area up to their chord error (~1e-5 relative).
    assert sum(areas) == pytest.approx(domain.area, rel=2e-5)


@pytest.mark.parametrize("name", ["square", "disk", "square_with_hole", "spline_with_cavity"])
def test_contains_agrees_with_an_independent_point_in_polygon(name):
    domain = GEOMETRIES[name]()
    rng = np.random.default_rng(0)
    points = domain.bbox[0] - 0.5 + (np.ptp(domain.bbox, axis=0) + 1.0) * rng.random((20000, 2))
    # Even-odd over all loops with matplotlib's point-in-polygon (holes flip membership).
    expected = np.zeros(len(points), dtype=bool)
    for polyline in domain.boundary:
        expected ^= MplPath(polyline).contains_points(points)
    # Points within the fine polyline's chord error of the curve may legitimately differ.
    decided = domain.distance_to_boundary(points) > 1e-4
    assert np.array_equal(domain.contains(points)[decided], expected[decided])


def test_distance_to_boundary_of_the_hole_domain_is_exact():
    domain = GEOMETRIES["square_with_hole"]()
    rng = np.random.default_rng(1)
    points = 6 * rng.random((5000, 2))
    to_sides = np.minimum.reduce([points[:, 0], 6 - points[:, 0], points[:, 1], 6 - points[:, 1]])
    to_sides = np.where(
        domain.contains(points) | (np.linalg.norm(points - 3, axis=1) < 0.5), to_sides, 0
    )
    expected = np.minimum(np.abs(to_sides), np.abs(np.linalg.norm(points - 3, axis=1) - 0.5))
    assert np.allclose(domain.distance_to_boundary(points), expected, atol=1e-5)


@pytest.mark.parametrize(
    ("build_domain", "parameter"),
    [
        (lambda: shapes.square_with_hole(hole_centre=(5.7, 3.0)), "hole_centre"),
        (lambda: shapes.square_with_hole(hole_radius=3.0), "hole_radius"),
        (
            lambda: shapes.spline_with_cavity(cavity=[(5.0, 5.0), (7.0, 5.0), (6.0, 7.0)]),
            "cavity",
        ),
        (
            lambda: shapes.spline_with_cavity(outline=[(0, 0), (1, 1), (2, 2)], cavity=None),
            "outline",
        ),
        (lambda: shapes.spline_with_cavity(outline=[(0, 0), (1, 0)], cavity=None), "outline"),
        (lambda: shapes.square(length=0.0), "length"),
        (lambda: shapes.disk(radius=-1.0), "radius"),
        (lambda: shapes.bar(length=0.0), "length"),
    ],
)
def test_bad_domains_name_the_parameter(build_domain, parameter):
    with pytest.raises(ValueError, match=parameter):
        build_domain()


def test_self_crossing_outline_is_refused():
    bow_tie = [(0, 0), (4, 4), (4, 0), (0, 4)]
    with pytest.raises(ValueError, match="outline"):
        shapes.spline_with_cavity(outline=bow_tie, cavity=None)


@pytest.mark.parametrize(
    ("call", "parameter"),
    [
        (lambda: meshing.mesh(shapes.disk(), 2.0), "mesh_size"),  # 3 elements across 6
        (lambda: meshing.mesh(shapes.square_with_hole(), 0.3), "mesh_size"),  # hole: 1.0 across
        (lambda: meshing.mesh(shapes.square(), 0.0), "mesh_size"),
        (lambda: meshing.mesh(shapes.disk(), 0.5, structured=True), "structured"),
        (lambda: particles.lattice(shapes.square_with_hole(), 0.3), "spacing"),
        (lambda: particles.random_points(shapes.disk(), -0.1), "spacing"),
        (lambda: particles.random_points(shapes.disk(), 0.1, jitter=0.7), "jitter"),
        (lambda: particles.gauss_points(meshing.mesh(shapes.square(), 1.0), 0), "order"),
    ],
)
def test_bad_sizes_name_the_parameter(call, parameter):
    with pytest.raises(ValueError, match=parameter):
        call()


# --------------------------------------------------------------------------- meshes


@pytest.fixture(scope="module")
def meshes():
    return {
        "square": meshing.mesh(shapes.square(), 0.25),
        "structured": meshing.mesh(shapes.square(), 0.25, structured=True),
        "disk": meshing.mesh(shapes.disk(), 0.2),
        "square_with_hole": meshing.mesh(shapes.square_with_hole(), 0.1),
        "spline_with_cavity": meshing.mesh(shapes.spline_with_cavity(), 0.1),
    }


def test_structured_square_is_the_full_lattice(meshes):
    mesh = meshes["structured"]
    assert len(mesh.nodes) == 25**2 and len(mesh.triangles) == 2 * 24**2
    on_lattice = np.round(mesh.nodes / 0.25)
    assert np.abs(on_lattice * 0.25 - mesh.nodes).max() < 1e-9  # transfinite interpolation noise
    assert len(np.unique(on_lattice, axis=0)) == 25**2


@pytest.mark.parametrize(
    "name", ["square", "structured", "disk", "square_with_hole", "spline_with_cavity"]
)
def test_mesh_indices_orientation_and_boundary(name, meshes):
    mesh = meshes[name]
    domain = GEOMETRIES["square" if name == "structured" else name]()
    assert mesh.nodes.dtype == np.float64 and mesh.triangles.dtype == np.int64
    assert mesh.triangles.min() == 0 and mesh.triangles.max() == len(mesh.nodes) - 1
    a, b, c = (mesh.nodes[mesh.triangles[:, k]] for k in range(3))
    twice_area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (
        c[:, 0] - a[:, 0]
    )
    assert (twice_area > 0).all()
    # Topological truth: boundary nodes are those of edges that only one triangle has.
    edges = np.sort(
        np.vstack(
            [mesh.triangles[:, [0, 1]], mesh.triangles[:, [1, 2]], mesh.triangles[:, [2, 0]]]
        ),
        axis=1,
    )
    unique_edges, count = np.unique(edges, axis=0, return_counts=True)
    assert np.array_equal(mesh.boundary_nodes, np.unique(unique_edges[count == 1]))
    # gmsh puts boundary nodes on the exact curves; the fine polyline is within ~1e-5 of them.
    assert domain.distance_to_boundary(mesh.nodes[mesh.boundary_nodes]).max() < 2e-5
    interior = np.setdiff1d(np.arange(len(mesh.nodes)), mesh.boundary_nodes)
    assert domain.contains(mesh.nodes[interior]).all()


def test_lumped_volumes_sum_to_the_area(meshes):
    volume = {name: particles.lumped_volume(mesh) for name, mesh in meshes.items()}
    assert volume["square"].sum() == pytest.approx(36.0, rel=1e-13)
    assert volume["structured"].sum() == pytest.approx(36.0, rel=1e-13)
    # A circle's mesh is the inscribed polygon: the exact area less one circular segment per
    # boundary edge (outside the chord for the disk, the hole's segments are added back).
    for name, radius, area, sign in [
        ("disk", 3.0, np.pi * 9.0, -1.0),
        ("square_with_hole", 0.5, 36.0 - np.pi * 0.25, 1.0),
    ]:
        mesh = meshes[name]
        on_circle = (
            np.abs(np.linalg.norm(mesh.nodes[mesh.segments] - 3.0, axis=2) - radius).max(axis=1)
            < 1e-9
        )
        chords = np.linalg.norm(np.diff(mesh.nodes[mesh.segments[on_circle]], axis=1)[:, 0], axis=1)
        expected = area + sign * circular_segment_area(chords, radius).sum()
        assert volume[name].sum() == pytest.approx(expected, rel=1e-12)
        assert abs(volume[name].sum() - area) > 1e-6  # the segment correction is not nothing
    assert volume["spline_with_cavity"].sum() == pytest.approx(
        GEOMETRIES["spline_with_cavity"]().area, rel=1e-3
    )


def test_bar_mesh_is_uniform():
    mesh = meshing.mesh(shapes.bar(), 0.5)
    assert np.allclose(np.sort(mesh.nodes[:, 0]), np.linspace(0, 50, 101))
    assert np.array_equal(np.sort(mesh.nodes[mesh.boundary_nodes, 0]), [0.0, 50.0])
    assert particles.lumped_volume(mesh).sum() == pytest.approx(50.0, rel=1e-14)


# --------------------------------------------------------------------------- Gauss points


@pytest.mark.parametrize("order", [1, 2, 3, 4, 5])
def test_gauss_points_integrate_monomials_exactly_on_the_square(order, meshes):
    points, weights, triangle = particles.gauss_points(meshes["square"], order)
    assert points.shape == (len(weights), 2) and triangle.dtype == np.int64
    for a in range(order + 1):
        for b in range(order + 1 - a):
            exact = 6.0 ** (a + 1) / (a + 1) * 6.0 ** (b + 1) / (b + 1)
            assert np.sum(weights * points[:, 0] ** a * points[:, 1] ** b) == pytest.approx(
                exact, rel=1e-12
            )


@pytest.mark.parametrize("order", [2, 4, 6])
def test_gauss_points_match_exact_triangle_integrals_on_the_disk(order, meshes):
    mesh = meshes["disk"]
    points, weights, triangle = particles.gauss_points(mesh, order)
    corners = mesh.nodes[mesh.triangles]
    centred = corners - 3.0  # moments about the centre keep the numbers O(1)
    local = points - 3.0
    for a in range(order + 1):
        for b in range(order + 1 - a):
            exact = triangle_integral(centred, a, b).sum()
            value = np.sum(weights * local[:, 0] ** a * local[:, 1] ** b)
            assert value == pytest.approx(exact, rel=1e-11, abs=1e-11)
    # One degree past the rule the match breaks: the check can tell.
    # One degree past the rule the match breaks (on one large triangle, where the error is
    # not hidden by h^(order+2)): the comparison can tell.
    one = Mesh(
        nodes=np.array([[0.0, 0.0], [1.0, 0.0], [0.3, 1.0]]),
        triangles=np.array([[0, 1, 2]]),
        segments=np.zeros((0, 2), dtype=np.int64),
        boundary_nodes=np.arange(3),
        mesh_size=1.0,
    )
    big_points, big_weights, _ = particles.gauss_points(one, order)
    for a in range(order + 2):
        b = order + 1 - a
        exact = triangle_integral(one.nodes[one.triangles], a, b).sum()
        error = abs(np.sum(big_weights * big_points[:, 0] ** a * big_points[:, 1] ** b) - exact)
        if error > 1e-9 * abs(exact):
            break
    else:
        pytest.fail(f"Gauss{order} also integrates degree {order + 1} exactly")
    # Every point lies in its own triangle (barycentric coordinates in [0, 1]).
    p0, p1, p2 = corners[triangle, 0], corners[triangle, 1], corners[triangle, 2]
    jac = np.stack([p1 - p0, p2 - p0], axis=2)
    barycentric = np.linalg.solve(jac, (points - p0)[:, :, None])[:, :, 0]
    assert (barycentric >= -1e-12).all() and (barycentric.sum(axis=1) <= 1 + 1e-12).all()


def test_gauss_points_on_the_bar_and_refinement_particles():
    mesh = meshing.mesh(shapes.bar(length=10.0), 0.5)
    points, weights, _ = particles.gauss_points(mesh, 5)
    for k in range(6):
        assert np.sum(weights * points[:, 0] ** k) == pytest.approx(
            10.0 ** (k + 1) / (k + 1), rel=1e-12
        )
    refinement = particles.refinement_particles(meshing.mesh(shapes.square(), 0.5), 2)
    assert (refinement.kind == particles.REFINEMENT).all() and (refinement.parent == -1).all()
    assert refinement.volume.sum() == pytest.approx(36.0, rel=1e-12)


# --------------------------------------------------------------------------- particles


@pytest.mark.parametrize("distribution", sorted(DISTRIBUTION_ARGS))
@pytest.mark.parametrize("name", sorted(GEOMETRIES))
def test_distributions(name, distribution):
    domain = GEOMETRIES[name]()
    spacing = SPACING[name]
    p = build(distribution, domain, spacing)
    n = len(p.x)
    assert p.x.shape == (n, domain.dim) and p.x.dtype == np.float64
    assert p.volume.shape == (n,) and p.kind.dtype == np.int8 and p.parent.dtype == np.int64
    assert (p.kind == particles.DOMAIN).all() and (p.parent == -1).all() and p.spacing == spacing
    boundary, interior = p.x[p.is_boundary], p.x[~p.is_boundary]
    assert domain.distance_to_boundary(boundary).max() < 2e-5
    assert domain.contains(interior).all()
    assert (
        domain.distance_to_boundary(interior).min()
        >= (0.5 if distribution != "mesh" else 0.2) * spacing
    )
    # Boundary particles about a spacing apart along the curve.
    if domain.dim == 2:
        from scipy.spatial import cKDTree

        gap = cKDTree(boundary).query(boundary, k=2)[0][:, 1]
        assert 0.5 * spacing < gap.min() and gap.max() < 1.5 * spacing
    # About one particle per spacing^d of area.
    # (equilateral triangles of side h have 2 / (sqrt(3) h^2) ~ 1.15 / h^2 vertices, and more
    # near the boundary)
    low, high = (1.0, 1.5) if distribution == "mesh" and domain.dim == 2 else (0.85, 1.2)
    if domain.dim == 3:  # a quarter of the particles on the surface of these small solids
        low, high = (0.75, 1.25)
    assert low < n * spacing**domain.dim / domain.area < high
    # (a tetrahedral mesh of the unit sphere at 0.1 misses the caps of its flat faces, about
    # (h / R)^2 / 3 of the volume)
    assert p.volume.sum() == pytest.approx(domain.area, rel=1e-3 if domain.dim < 3 else 5e-3)
    if distribution != "mesh":
        # boundary particles on the curve count half a cell, interior ones a whole cell; on
        # a 3D lattice half a cell per box face a particle lies on (the trapezoid weights)
        inner = p.volume[~p.is_boundary]
        share = np.full(int(p.is_boundary.sum()), 0.5)
        if domain.dim == 3 and distribution == "lattice":
            lower, upper = domain.bbox
            on_faces = ((np.abs(p.x[p.is_boundary] - lower) <= 1e-9)
                        | (np.abs(p.x[p.is_boundary] - upper) <= 1e-9)).sum(axis=1)
            share = np.where(on_faces > 0, 0.5**on_faces, 0.5)
        assert np.allclose(p.volume[p.is_boundary], share * inner[0]) and np.ptp(inner) == 0
        assert inner[0] == pytest.approx(spacing**domain.dim, rel=0.1 if domain.dim < 3 else 0.2)
    # Stored in Morton order: sorting again changes nothing.
    assert np.array_equal(particles.morton_order(p.x, domain.bbox), np.arange(n))


def test_lattice_on_the_square_is_the_full_lattice():
    p = particles.lattice(shapes.square(), 0.2)
    assert len(p.x) == 31**2 and p.is_boundary.sum() == 4 * 30
    assert np.allclose(np.round(p.x / 0.2), p.x / 0.2, atol=1e-9)


def test_morton_order_is_z_order():
    x = np.array([[1, 1], [0, 0], [1, 0], [0, 1], [2, 0], [3, 3]], dtype=float)
    order = particles.morton_order(x, np.array([[0.0, 0.0], [3.0, 3.0]]))
    # Z-order on a 4 x 4 grid: (0,0) (1,0) (0,1) (1,1) (2,0) ... (3,3).
    assert np.array_equal(x[order], [[0, 0], [1, 0], [0, 1], [1, 1], [2, 0], [3, 3]])


@pytest.mark.parametrize("jitter", [None, 0.3])
def test_random_particles_are_reproducible(jitter):
    domain = shapes.square_with_hole()
    first = particles.random_points(domain, 0.1, seed=7, jitter=jitter)
    again = particles.random_points(domain, 0.1, seed=7, jitter=jitter)
    other = particles.random_points(domain, 0.1, seed=8, jitter=jitter)
    assert np.array_equal(first.x, again.x) and np.array_equal(first.volume, again.volume)
    assert first.x.shape != other.x.shape or not np.allclose(first.x, other.x)
    # The boundary particles are the curve's, whatever the seed.
    assert np.array_equal(
        np.sort(first.x[first.is_boundary], axis=0), np.sort(other.x[other.is_boundary], axis=0)
    )


def test_jitter_moves_lattice_points_by_at_most_the_amplitude():
    domain = shapes.square()
    lattice = particles.lattice(domain, 0.1)
    jittered = particles.random_points(domain, 0.1, seed=0, jitter=0.3)
    from scipy.spatial import cKDTree

    moved = cKDTree(lattice.x).query(jittered.x[~jittered.is_boundary])[0]
    assert moved.max() <= 0.3 * np.sqrt(2) * 0.1 + 1e-12 and moved.mean() > 0.05 * 0.1


def test_mesh_particles_carry_their_renumbered_mesh():
    p = particles.mesh_vertices(shapes.disk(), 0.2)
    assert np.array_equal(p.mesh.nodes, p.x)
    assert np.array_equal(np.flatnonzero(p.is_boundary), p.mesh.boundary_nodes)
    assert np.allclose(particles.lumped_volume(p.mesh), p.volume)


def test_missing_gmsh_names_the_system_packages(monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "gmsh", None)  # makes `import gmsh` fail
    with pytest.raises(ImportError, match="libglu1-mesa"):
        meshing.mesh(shapes.square(), 1.0)
