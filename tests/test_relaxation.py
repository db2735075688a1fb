"""Relaxed random particles (particles.relax): no near-coincident pairs, and an operator that
no longer grows where the unrelaxed points' does."""

import numpy as np
from conftest import composed

from sphpf.discretization.build import discretize
from sphpf.geometry import shapes
from sphpf.particles import random_points
from sphpf.relaxation import spacing_statistics
from sphpf.stability import forward_euler_report


def disk_operator(relax: int):
    config = composed("scene=heat", "geometry=disk", "particles=random", "particles.spacing=0.1",
                      f"particles.relax={relax}", "kernel=mls_s4", base=())
    disc = discretize(config)
    return disc, forward_euler_report(disc.ops.folded_laplacian())


def test_relaxation_removes_the_growing_modes_of_uniform_random_points():
    drawn, drawn_report = disk_operator(0)
    relaxed, relaxed_report = disk_operator(10)
    assert drawn_report.growing and drawn_report.method == "dense"  # max Re(lambda) ~ 37
    assert not relaxed_report.growing
    # the explicit bound grows several fold once the clusters are spread (0.57e-3 -> 2.7e-3)
    assert relaxed_report.dt_max > 3 * drawn_report.dt_max
    before = spacing_statistics(drawn.particles.x, 0.1)
    after = spacing_statistics(relaxed.particles.x, 0.1)
    assert before["nearest_min"] < 0.1 and after["nearest_min"] > 0.5
    assert after["nearest_std"] < 0.5 * before["nearest_std"]


def test_relaxed_points_stay_inside_clear_of_the_wall_and_disordered():
    domain = shapes.disk()
    drawn = random_points(domain, 0.15, seed=2)
    relaxed = random_points(domain, 0.15, seed=2, relax=10)
    assert len(relaxed) == len(drawn)
    assert np.array_equal(relaxed.x[relaxed.is_boundary], drawn.x[drawn.is_boundary])
    interior = relaxed.x[~relaxed.is_boundary]
    assert domain.contains(interior).all()
    assert domain.distance_to_boundary(interior).min() >= 0.5 * 0.15 * (1 - 1e-9)
    # still no lattice: the nearest-neighbour distances keep a spread
    assert spacing_statistics(relaxed.x, 0.15)["nearest_std"] > 0.03
