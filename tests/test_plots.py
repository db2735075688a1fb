"""Figures show the domain as it is: no triangle of a hole is painted, walls come from the
result file."""

import numpy as np
import xarray as xr

from sphpf.geometry import shapes
from sphpf.plots.dendrite import domain_triangulation, method, wall_loops
from sphpf.scenes.dendrite import walls


def test_triangles_of_a_hole_are_masked_and_the_rest_kept():
    domain = shapes.square_with_hole(length=2.0, hole_radius=0.4, hole_centre=(1.0, 1.0))
    grid = np.linspace(0.0, 2.0, 41)
    X, Y = np.meshgrid(grid, grid)
    nodes = np.column_stack([X.ravel(), Y.ravel()])
    nodes = nodes[domain.contains(nodes)]
    ds = xr.Dataset(walls(domain))
    loops = wall_loops(ds)
    assert len(loops) == 2  # the outer square and the hole, read back from the variables
    triangulation = domain_triangulation(nodes[:, 0], nodes[:, 1], loops)
    centroids = nodes[triangulation.triangles].mean(axis=1)
    inside = domain.contains(centroids)
    # a masked triangle lies in the hole; a kept one in the domain
    assert inside[~triangulation.mask].all()
    assert not inside[triangulation.mask].any()
    assert triangulation.mask.sum() >= 8  # the Delaunay triangulation did span the hole


def test_fd_figures_name_the_stencil_not_a_kernel():
    assert method(xr.Dataset(attrs={"solver": "fd", "fd_laplacian": 9, "kernel": "rbf_ge"})) \
        == "FD, 9-point"
    assert method(xr.Dataset(attrs={"solver": "sph_pfm", "kernel": "mls_s4"})) \
        == "sph_pfm, mls_s4"
