"""Ghost particles (paper section 2.2.3): positions, normals, signing, and the zero-flux copy."""

import numpy as np
import pytest
from conftest import DISTRIBUTION_ARGS, SPACING
from conftest import build_distribution as build
from scipy.spatial import cKDTree

from sphpf import particles
from sphpf.boundary.distance import normal_lines, orient_outward, signed_distance, unsigned_distance
from sphpf.boundary.ghosts import (
    append_ghosts,
    copy_parents,
    ghost_pairs,
    ghost_particles,
    mean_neighbour_distance,
)
from sphpf.boundary.walls import wall_ghosts
from sphpf.geometry import GEOMETRIES, shapes
from sphpf.plots.particles import plot_particles


def angle_degrees(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    cosine = np.sum(a * b, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))


def polyline_normals(domain, points: np.ndarray) -> np.ndarray:
    """Outward normal of the fine boundary polyline's nearest segment (outer CCW, holes CW:
    the outward normal is the tangent turned clockwise on every loop)."""
    starts = np.vstack(domain.boundary)
    ends = np.vstack([np.roll(p, -1, axis=0) for p in domain.boundary])
    segment = ends - starts
    t = np.clip(
        np.einsum("psd,sd->ps", points[:, None, :] - starts[None], segment)
        / np.sum(segment**2, axis=1),
        0,
        1,
    )
    gap = np.linalg.norm(
        points[:, None, :] - (starts[None] + t[:, :, None] * segment[None]), axis=2
    )
    tangent = segment[np.argmin(gap, axis=1)]
    return (
        np.column_stack([tangent[:, 1], -tangent[:, 0]]) / np.linalg.norm(tangent, axis=1)[:, None]
    )


# --------------------------------------------------------------------------- ghosts everywhere


@pytest.mark.parametrize("distribution", sorted(DISTRIBUTION_ARGS))
@pytest.mark.parametrize("name", sorted(GEOMETRIES))
def test_ghosts_lie_outside_and_normals_point_out(name, distribution):
    domain = GEOMETRIES[name]()
    spacing = SPACING[name]
    p = build(distribution, domain, spacing)
    # in 3D from the domain's exact walls (sphpf.boundary.walls), in 1D and 2D from the
    # boundary particles alone
    ghosts = wall_ghosts(p, domain) if domain.dim == 3 else ghost_particles(p)
    assert np.array_equal(ghosts.parent, np.flatnonzero(p.is_boundary))
    assert not domain.contains(ghosts.x).any()
    parent_x = p.x[ghosts.parent]
    # The normal points out right at the boundary, not only a spacing away.
    assert not domain.contains(parent_x + 0.05 * spacing * ghosts.normal).any()
    assert domain.contains(parent_x - 0.05 * spacing * ghosts.normal).all()
    assert np.allclose(np.linalg.norm(ghosts.normal, axis=1), 1.0)
    assert np.allclose(np.linalg.norm(ghosts.x - parent_x, axis=1), spacing)  # delta_2 = spacing
    if domain.dim == 2:
        # Against the exact curve's normal (fine polyline); loose here, tight below.
        assert angle_degrees(ghosts.normal, polyline_normals(domain, parent_x)).max() < 50.0


@pytest.mark.parametrize("distribution", sorted(DISTRIBUTION_ARGS))
def test_normals_on_the_disk_are_radial(distribution):
    p = build(distribution, shapes.disk(), 0.1)
    ghosts = ghost_particles(p)
    exact = p.x[ghosts.parent] - 3.0
    error = angle_degrees(ghosts.normal, exact)
    assert error.max() < 3.0, f"max normal error {error.max():.3f} deg"


@pytest.mark.parametrize("distribution", sorted(DISTRIBUTION_ARGS))
@pytest.mark.parametrize("spacing", [0.25, 0.1])
def test_normals_at_the_hole_point_into_it_and_square_edges_are_exact(distribution, spacing):
    p = build(distribution, shapes.square_with_hole(), spacing)
    ghosts = ghost_particles(p)
    x = p.x[ghosts.parent]
    radial = x - 3.0
    on_hole = np.abs(np.linalg.norm(radial, axis=1) - 0.5) < 1e-4
    assert on_hole.sum() >= 12
    hole_error = angle_degrees(ghosts.normal[on_hole], -radial[on_hole])  # into the cavity
    assert hole_error.max() < 3.0, f"max hole normal error {hole_error.max():.3f} deg"
    # The square's sides: exact axis normals, also next to the corners; corners diagonal.
    exact = np.zeros_like(x)
    exact[x[:, 0] < 1e-12, 0] -= 1
    exact[x[:, 0] > 6 - 1e-12, 0] += 1
    exact[x[:, 1] < 1e-12, 1] -= 1
    exact[x[:, 1] > 6 - 1e-12, 1] += 1
    on_square = ~on_hole
    assert np.all(np.abs(exact[on_square]).sum(axis=1) > 0)
    assert angle_degrees(ghosts.normal[on_square], exact[on_square]).max() < 1e-6


def test_normals_on_the_spline_follow_the_curve():
    domain = shapes.spline_with_cavity()
    for distribution in ("lattice", "mesh"):
        p = build(distribution, domain, 0.05)
        ghosts = ghost_particles(p)
        error = angle_degrees(ghosts.normal, polyline_normals(domain, p.x[ghosts.parent]))
        assert error.max() < 2.0, f"{distribution}: max spline normal error {error.max():.3f} deg"


@pytest.mark.parametrize("distribution", sorted(DISTRIBUTION_ARGS))
def test_bar_ghosts_sit_one_spacing_beyond_the_ends(distribution):
    p = build(distribution, shapes.bar(), 0.5)
    ghosts = ghost_particles(p)
    order = np.argsort(ghosts.x[:, 0])
    assert np.allclose(ghosts.x[order, 0], [-0.5, 50.5], atol=1e-12)
    assert np.allclose(ghosts.normal[order, 0], [-1.0, 1.0])


# --------------------------------------------------------------------------- signing


@pytest.mark.parametrize("name", ["square_with_hole", "spline_with_cavity"])
def test_unsigned_distance_puts_cavity_ghosts_inside_the_domain(name):
    """The paper's Fig. 5: right on the outer boundary, wrong at the cavity."""
    domain = GEOMETRIES[name]()
    p = particles.lattice(domain, 0.1)
    unsigned = ghost_particles(p, signed=False)
    parent_x = p.x[unsigned.parent]
    outward = polyline_normals(domain, parent_x)
    cavity = cKDTree(domain.loops[1].polyline).query(parent_x)[0] < 1e-2  # loops[1]: the cavity
    assert 10 < cavity.sum() < len(cavity)
    inside = domain.contains(unsigned.x)
    assert inside[cavity].all() and not inside[~cavity].any()
    assert (np.sum(unsigned.normal[cavity] * outward[cavity], axis=1) < 0).all()
    # Signing fixes exactly those.
    signed = ghost_particles(p, signed=True)
    assert not domain.contains(signed.x).any()


@pytest.mark.parametrize("name", ["disk", "square"])
def test_unsigned_distance_is_enough_without_a_cavity(name):
    domain = GEOMETRIES[name]()
    p = particles.lattice(domain, 0.1)
    assert not domain.contains(ghost_particles(p, signed=False).x).any()


def test_signed_distance_has_the_sign_and_size_of_the_exact_one():
    domain = shapes.square_with_hole()
    p = particles.mesh_vertices(domain, 0.1)
    boundary_x = p.x[p.is_boundary]
    grid = unsigned_distance(boundary_x, 0.1, band=3)
    lines = normal_lines(boundary_x, grid)
    oriented = orient_outward(boundary_x, lines, p.x[~p.is_boundary])
    signed = signed_distance(boundary_x, grid, oriented, delta1=0.05)
    exact = domain.distance_to_boundary(grid.vertices)
    exact_sign = np.where(domain.contains(grid.vertices), -1.0, 1.0)
    decided = exact > 1e-3
    assert np.array_equal(np.sign(signed.phi[decided]), exact_sign[decided])
    # Chords of the hole sit inside the circle by at most r (1 - cos(h / 2r)) ~ 2.5e-3.
    assert np.abs(np.abs(signed.phi) - exact).max() < 3e-3
    # The band holds every grid vertex within 2 cells of a boundary particle.
    h = grid.cell_size
    lower = grid.vertices.min(axis=0)
    steps = np.round((grid.vertices.max(axis=0) - lower) / h).astype(int) + 1
    lattice = lower + h * np.stack(
        np.meshgrid(*[np.arange(k) for k in steps], indexing="ij"), -1
    ).reshape(-1, 2)
    near = lattice[cKDTree(boundary_x).query(lattice)[0] <= 2 * h]
    assert cKDTree(grid.vertices).query(near)[0].max() < 1e-9


def test_delta2_from_the_neighbours():
    p = particles.lattice(shapes.square(), 0.1)
    delta2 = mean_neighbour_distance(p, count=3)
    ghosts = ghost_particles(p, delta2=delta2)
    assert np.allclose(np.linalg.norm(ghosts.x - p.x[ghosts.parent], axis=1), delta2)
    # On a lattice edge the 3 nearest are at one spacing; at a corner one is diagonal.
    assert np.isclose(delta2.min(), 0.1) and np.isclose(delta2.max(), (0.2 + 0.1 * np.sqrt(2)) / 3)


# --------------------------------------------------------------------------- appending and copying


def test_append_ghosts_and_copy_parents():
    p = particles.mesh_vertices(shapes.disk(), 0.25)
    ghosts = ghost_particles(p)
    with_ghosts = append_ghosts(p, ghosts)
    n, g = len(p.x), len(ghosts.x)
    assert len(with_ghosts.x) == n + g
    assert np.array_equal(with_ghosts.x[:n], p.x)
    assert (with_ghosts.kind[n:] == particles.GHOST).all() and (
        with_ghosts.kind[:n] == particles.DOMAIN
    ).all()
    assert (
        np.array_equal(with_ghosts.parent[n:], ghosts.parent)
        and (with_ghosts.parent[:n] == -1).all()
    )
    assert np.array_equal(with_ghosts.volume[n:], p.volume[ghosts.parent])
    assert not with_ghosts.is_boundary[n:].any()

    ghost_index, parent_index = ghost_pairs(with_ghosts)
    assert np.array_equal(ghost_index, np.arange(n, n + g))
    field = np.random.default_rng(0).random(n + g)
    before = field.copy()
    copy_parents(field, ghost_index, parent_index)
    assert np.array_equal(field[n:], before[ghosts.parent])  # Eq. 90
    assert np.array_equal(field[:n], before[:n])


def test_plot_particles_writes_a_png(tmp_path):
    p = particles.lattice(shapes.square_with_hole(), 0.25)
    ghosts = ghost_particles(p)
    path = plot_particles(
        append_ghosts(p, ghosts), ghosts.normal, tmp_path / "ghosts.png"
    )
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 10_000
    with pytest.raises(ValueError, match="normals"):
        plot_particles(
            append_ghosts(p, ghosts), ghosts.normal[:-1], tmp_path / "bad.png"
        )


def test_bad_arguments_name_the_parameter():
    p = particles.lattice(shapes.square(), 0.5)
    with pytest.raises(ValueError, match="band"):
        ghost_particles(p, band=1)
    with pytest.raises(ValueError, match="delta1"):
        ghost_particles(p, delta1=0.0)
    with pytest.raises(ValueError, match="delta2"):
        ghost_particles(p, delta2=-1.0)
