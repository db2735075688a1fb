"""Figures show the domain as it is: no triangle of a hole is painted, walls come from the
result file."""

import numpy as np
import xarray as xr
from scipy.spatial import Delaunay

from sphpf.driver.outputs import walls
from sphpf.geometry import shapes
from sphpf.geometry.curves import triangles_inside
from sphpf.io import wall_loops
from sphpf.plots.dendrite import method


def test_triangles_of_a_hole_are_masked_and_the_rest_kept():
    domain = shapes.square_with_hole(length=2.0, hole_radius=0.4, hole_centre=(1.0, 1.0))
    grid = np.linspace(0.0, 2.0, 41)
    X, Y = np.meshgrid(grid, grid)
    nodes = np.column_stack([X.ravel(), Y.ravel()])
    nodes = nodes[domain.contains(nodes)]
    ds = xr.Dataset(walls(domain))
    loops = wall_loops(ds)
    assert len(loops) == 2  # the outer square and the hole, read back from the variables
    kept = triangles_inside(nodes, loops)
    every = Delaunay(nodes).simplices
    # the kept triangles lie in the domain, the dropped ones in the hole
    assert domain.contains(nodes[kept].mean(axis=1)).all()
    assert len(every) - len(kept) >= 8  # Delaunay did bridge the hole
    a, b, c = (nodes[kept[:, k]] for k in range(3))
    area = 0.5 * ((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    assert (area > 0).all()  # counter-clockwise
    # the triangles tile the domain: their area is the square's less the hole's polygon
    hole = np.pi * 0.4**2
    assert abs(area.sum() - (4.0 - hole)) < 0.02


def test_fd_figures_name_the_stencil_not_a_kernel():
    assert method(xr.Dataset(attrs={"solver": "fd", "fd_laplacian": 9, "kernel": "rbf_ge"})) \
        == "FD, 9-point"
    assert method(xr.Dataset(attrs={"solver": "sph_pfm", "kernel": "mls_s4"})) \
        == "sph_pfm, mls_s4"
    # a band run: psi's stencil and the domain particles' kernel
    assert method(xr.Dataset(attrs={"solver": "sph_pfm", "kernel": "rbf_ge",
                                    "narrow_band": "on", "band_kernel": "mls_s4"})) \
        == "band mls_s4, particles rbf_ge"
