"""Kobayashi's model on the 3D FD grid (sphpf.solvers.fd3d, the grid3d stepper) and scene
seed in 3D, each against an independent truth: the 2D FD baseline on a field uniform along z
(Eq. 26's cubic form with n_z = 0 is its cos 4 theta, the divergence-form flux its cross
terms), the cube's symmetry of a corner seed (tips along x, y, z equal), and the refusals."""

import math

import numpy as np
import pytest
from conftest import composed

from sphpf import ConfigError
from sphpf.io import load
from sphpf.models.kobayashi import KobayashiParams
from sphpf.runner import run, validate
from sphpf.solvers import fd, fd3d


def disk_seed(nx, ny, dx, radius=0.12):
    x, y = (np.arange(nx) + 0.5) * dx, (np.arange(ny) + 0.5) * dx
    X, Y = np.meshgrid(x, y)
    return 0.5 * (1.0 - np.tanh((np.hypot(X - 0.2, Y - 0.17) - radius) / 0.02))


@pytest.mark.parametrize("theta0_degrees", [0.0, 30.0])
@pytest.mark.parametrize("points_2d, points_3d", [(5, 7), (9, 19)])
def test_a_field_uniform_along_z_steps_as_the_2d_baseline(points_2d, points_3d,
                                                          theta0_degrees):
    """eps_bar (1 - 3 delta + 4 delta sum n^4) with n_z = 0 is eps_bar (1 + delta cos 4
    theta), |grad psi|^2 eps deps/d(grad psi) the 2D cross fluxes eps eps' (-psi_y, psi_x),
    and the 7- and 19-point stencils on a z-invariant field the 5- and 9-point ones: 40 steps
    of a growing seed (a strong anisotropy, conductivities that differ, so k(psi) matters)
    agree with the 2D code (atan2 and cos there, polynomials here) to rounding."""
    params = KobayashiParams(delta=0.05, conductivity_liquid=1.0, conductivity_solid=1.5,
                             theta0=math.radians(theta0_degrees))
    nx, ny, nz, dx = 24, 20, 3, 0.02
    psi2 = disk_seed(nx, ny, dx)
    dt = 0.5 * min(fd.stable_dt(params, dx, points_2d)["dt_max"],
                   fd3d.stable_dt(params, dx, points_3d)["dt_max"])
    state2 = fd.new_state(psi2, np.full_like(psi2, params.T_melt))
    for _ in range(40):
        fd.step(state2, params, dx, dt, points_2d)
    grid = fd3d.Grid3(nx, ny, nz, dx)
    psi3 = np.broadcast_to(psi2, grid.shape).copy()
    state3 = fd3d.run(params, grid, psi3, np.full(grid.shape, params.T_melt), dt, 40,
                      points_3d)
    assert np.abs(state2.psi_interior - psi2).max() > 0.2  # the seed did grow
    assert np.abs(state2.T_interior - params.T_melt).max() > 0.1  # and released heat
    assert np.abs(state3.psi_interior - state2.psi_interior[None]).max() < 1e-12
    assert np.abs(state3.T_interior - state2.T_interior[None]).max() < 1e-12
