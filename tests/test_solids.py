"""3D domains (sphpf.geometry.solids): exact signed distances and normals, tetrahedral meshes
and the particle distributions on them, against independent truths."""

import numpy as np
import pytest

from sphpf import ConfigError, particles
from sphpf.geometry import GEOMETRIES, dimension, meshing, solids

SOLIDS = sorted(solids.SOLIDS)


def brute_force_distance(domain, x, samples=400_000, seed=1):
    """Distance to a dense random sample of the boundary: an upper bound within the sample's
    gap of the exact distance."""
    surface = domain.surface(np.sqrt(domain.area ** (2 / 3) * 6 / samples))
    from scipy.spatial import cKDTree

    return cKDTree(surface).query(x)[0], surface


@pytest.mark.parametrize("name", SOLIDS)
def test_the_dimension_follows_the_geometry(name):
    domain = GEOMETRIES[name]()
    assert domain.dim == dimension(name) == 3 and domain.loops == ()
    assert dimension("square") == 2 and dimension("bar") == 1


@pytest.mark.parametrize("name", SOLIDS)
def test_signed_distance_is_exact_against_a_dense_surface(name):
    domain = GEOMETRIES[name]()
    rng = np.random.default_rng(0)
    lower, upper = domain.bbox
    x = lower - 0.2 + (upper - lower + 0.4) * rng.random((400, 3))
    phi = domain.signed_distance(x)
    near, surface = brute_force_distance(domain, x)
    gap = np.sqrt(domain.area ** (2 / 3) * 6 / 400_000)
    assert np.all(np.abs(np.abs(phi) - near) < 2 * gap)
    assert np.array_equal(phi <= 0, domain.contains(x))
    assert np.abs(domain.signed_distance(surface)).max() < 1e-12


def test_wall_normals_point_out_of_the_domain():
    domain = solids.box_with_sphere_hole()
    hole = domain.walls[-1]
    x = np.array([[0.5, 0.0, 0.0], [0.0, 0.4, 0.0]])
    assert np.allclose(hole.normal(x), [[-1, 0, 0], [0, -1, 0]])  # into the cavity
    assert np.allclose(solids.sphere().walls[0].normal(x), [[1, 0, 0], [0, 1, 0]])
    assert np.allclose(domain.walls[1].normal(x), [[1, 0, 0]] * 2)  # the +x face


def test_hostile_solids_are_refused_naming_the_parameter():
    with pytest.raises(ConfigError, match="hole_radius=2.*strictly inside"):
        solids.box_with_sphere_hole(hole_radius=2.0)
    with pytest.raises(ConfigError, match="origin must be three"):
        solids.box(origin=(0.0, 0.0))
    with pytest.raises(ConfigError, match="radius must be a positive"):
        solids.sphere(radius=-1.0)


@pytest.mark.parametrize("name, size", [("box", 0.2), ("sphere", 0.2),
                                        ("box_with_sphere_hole", 0.1)])
def test_tetrahedral_meshes_fill_the_solid(name, size):
    domain = GEOMETRIES[name]()
    mesh = meshing.mesh(domain, size)
    corner = mesh.nodes[mesh.tetrahedra]
    volume = np.linalg.det(corner[:, 1:] - corner[:, :1]) / 6
    assert (volume > 0).all()  # positively oriented
    # flat faces: exact; the sphere's faceted surface misses ~ (h / R)^2 / 3 of it
    assert volume.sum() == pytest.approx(domain.area, rel=1e-12 if name == "box" else 0.03)
    on_surface = np.abs(domain.signed_distance(mesh.nodes[mesh.boundary_nodes]))
    assert on_surface.max() < 1e-12  # gmsh's surface nodes lie on the exact walls
    assert particles.lumped_volume(mesh).sum() == pytest.approx(volume.sum(), rel=1e-12)


def test_the_box_lattice_is_the_full_cubic_lattice():
    p = particles.lattice(solids.box(), 0.1)
    assert len(p.x) == 11**3 and p.is_boundary.sum() == 11**3 - 9**3
    assert np.allclose(np.round(p.x / 0.1), p.x / 0.1, atol=1e-9)


def test_morton_order_interleaves_three_axes():
    cube = np.array([[i, j, k] for k in range(2) for j in range(2) for i in range(2)], float)
    order = particles.morton_order(cube[::-1], np.array([[0.0] * 3, [1.0] * 3]))
    assert np.array_equal(cube[::-1][order], cube)  # x fastest, then y, then z


def test_relaxed_particles_stay_inside_the_sphere_and_spread():
    domain = solids.sphere()
    drawn = particles.random_points(domain, 0.15, seed=2)
    relaxed = particles.random_points(domain, 0.15, seed=2, relax=20)
    from sphpf.relaxation import spacing_statistics

    before = spacing_statistics(drawn.x, 0.15)
    after = spacing_statistics(relaxed.x, 0.15)
    assert after["nearest_min"] > 1.5 * before["nearest_min"]
    assert domain.contains(relaxed.x).all()
    interior = relaxed.x[~relaxed.is_boundary]
    assert domain.distance_to_boundary(interior).min() >= 0.5 * 0.15 * (1 - 1e-9)
