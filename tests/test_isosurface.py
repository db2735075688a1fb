"""The isosurface of a sphere's distance field: marching cubes' surface against the exact
area 4 pi r^2 (second order in the grid spacing), the octant unfolded into the whole
sphere, and the shaded figure drawn headless."""

import math

import numpy as np
import pytest

from sphpf.plots.isosurface import draw_isosurface, isosurface, mirrored, surface_area


def sphere_field(cells: int, radius: float = 0.7, half: float = 1.0):
    spacing = 2.0 * half / (cells - 1)
    axis = np.linspace(-half, half, cells)
    x, y, z = np.meshgrid(axis, axis, axis, indexing="ij")
    return np.sqrt(x**2 + y**2 + z**2) - radius, spacing, -half


def test_the_sphere_surface_converges_to_its_exact_area():
    errors = []
    for cells in (21, 41):
        field, spacing, lower = sphere_field(cells)
        vertices, faces = isosurface(field, 0.0, spacing, (lower,) * 3)
        radii = np.linalg.norm(vertices, axis=1)
        assert np.abs(radii - 0.7).max() < 0.05 * spacing  # vertices on the sphere
        errors.append(abs(surface_area(vertices, faces) / (4 * math.pi * 0.7**2) - 1))
    assert errors[1] < 1e-2
    assert math.log2(errors[0] / errors[1]) > 1.6  # second order, up to the sampling


def test_the_octant_unfolds_into_the_whole_crystal():
    centres = (np.arange(40) - 19.5) * 0.05  # cells symmetric about the planes x, y, z = 0
    x, y, z = np.meshgrid(centres, centres, centres, indexing="ij")
    whole = np.sqrt(x**2 + y**2 + z**2) - 0.7
    np.testing.assert_array_equal(mirrored(whole[20:, 20:, 20:]), whole)


def test_nodes_on_the_octants_planes_unfold_with_each_plane_once():
    nodes = (np.arange(41) - 20) * 0.05  # lattice particles: nodes on the planes x, y, z = 0
    x, y, z = np.meshgrid(nodes, nodes, nodes, indexing="ij")
    whole = np.sqrt(x**2 + 2 * y**2 + 3 * z**2) - 0.7
    np.testing.assert_array_equal(mirrored(whole[20:, 20:, 20:], on_planes=True), whole)


def test_a_level_that_is_not_crossed_is_refused_and_the_figure_draws():
    field, spacing, lower = sphere_field(21)
    with pytest.raises(ValueError, match="level 5 is not crossed"):
        isosurface(field, 5.0, spacing)
    from matplotlib.figure import Figure

    figure = Figure()
    axes = figure.add_subplot(projection="3d")
    draw_isosurface(axes, *isosurface(field, 0.0, spacing, (lower,) * 3))
    assert len(axes.collections) == 1 and axes.get_xlim()[1] == pytest.approx(0.7, abs=0.05)


def test_the_3d_crystals_figure_reaches_its_recorded_tip(tmp_path):
    """A small Karma-Rappel crystal in the octant (19-point FD): the result's cells read back
    as the grid they are, and the unfolded phi = 0 surface reaches along x as far as the
    tip the run recorded (the probe's own interpolation along the axis), within a tenth of
    a cell."""
    from conftest import composed

    from sphpf.io import load
    from sphpf.plots.crystal3d import cell_field
    from sphpf.runner import run

    config = composed("scene=kr_steady_tip", "geometry=octant", "geometry.length=16",
                      "solver=fd", "narrow_band=off", "model.undercooling=-0.45",
                      "model.eps4=0.0171", "solver.laplacian=19", "t_end=20",
                      "scene.velocity_window=10", "scene.record_interval=2", "scene.radius=5",
                      "output.plot=true", base=())
    path = run(config, tmp_path)
    assert (tmp_path / "crystal_3d.png").exists()
    ds = load(path)
    field, size, lower = cell_field(ds)
    assert field.shape == (20, 20, 20) and size == pytest.approx(0.8)
    assert lower == pytest.approx([0.4, 0.4, 0.4])
    whole = mirrored(field)
    vertices, _ = isosurface(whole, 0.0, size, -(field.shape[0] - 0.5) * size * np.ones(3))
    on_axis = np.abs(vertices[:, 1:]).max(axis=1) < 0.5 * size
    assert vertices[on_axis, 0].max() == pytest.approx(float(ds.tip_phi0[-1]), abs=0.1 * size)
