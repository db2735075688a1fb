"""The particle solver (Eqs. 37-38) against the finite-difference baseline on one box."""

from functools import cache

import numpy as np
import pytest
import scipy.sparse as sp

from sphpf import ConfigError, NumericalError, particles
from sphpf.approx import build_interpolants
from sphpf.boundary.ghosts import ghost_particles
from sphpf.diagnostics import solid_fraction
from sphpf.geometry import shapes
from sphpf.models.kobayashi import KobayashiParams
from sphpf.operators import ParticleOperators, laplacian_weights
from sphpf.solvers.fd_loop import run_fd
from sphpf.solvers.sph_pfm import Stepper, choose_dt, step_bounds

SPACING = 0.02
LENGTH = 1.2


@cache
def lattice_operators(family):
    domain = shapes.square(length=LENGTH)
    ps = particles.lattice(domain, SPACING)
    ghosts = ghost_particles(ps)
    n = len(ps)
    # mirror ghosts in two layers (the support is 2.5 spacings): each takes the value at its
    # mirror point inside, which on a straight wall of a lattice is a particle
    layers = (1, 2)
    ghost_x = np.vstack([ps.x[ghosts.parent] + k * SPACING * ghosts.normal for k in layers])
    mirror = np.vstack([ps.x[ghosts.parent] - k * SPACING * ghosts.normal for k in layers])
    interp_mirror = build_interpolants("mls_s4", mirror, ps.x, 2.5 * SPACING)
    ghost_map = sp.csr_matrix((interp_mirror.N, interp_mirror.indices, interp_mirror.indptr),
                              shape=(len(mirror), n))
    points = np.vstack([ps.x, ghost_x])
    interp = build_interpolants(family, ps.x, points, 2.5 * SPACING, gamma=0.01)
    ops = ParticleOperators(
        n, interp.indptr, interp.indices, np.ascontiguousarray(interp.dNdx),
        np.ascontiguousarray(interp.dNdy), laplacian_weights(ps.x, points, interp, "corrected"),
        ghost_map.indptr.astype(np.int64), ghost_map.indices.astype(np.int64), ghost_map.data)
    return ps, ops


@cache
def bounds_of(family):
    return step_bounds(lattice_operators(family)[1], KobayashiParams())


@pytest.fixture(scope="module")
def fd_reference():
    cells = int(round(LENGTH / SPACING))
    result = run_fd(KobayashiParams(), cells, cells, SPACING, 5e-5, 400, laplacian=9,
                    record_every=400)
    return float(result.solid_fraction[-1])


@pytest.mark.parametrize("family", ["mls_s4", "rbf_ge"])
def test_solid_fraction_matches_finite_differences(family, fd_reference):
    ps, ops = lattice_operators(family)
    params = KobayashiParams()
    dt = choose_dt("auto", bounds_of(family))
    centre = LENGTH / 2
    psi0 = (np.hypot(ps.x[:, 0] - centre, ps.x[:, 1] - centre) < 0.1).astype(float)
    stepper = Stepper(ops, params, psi0, np.zeros(len(ps)), dt)
    for _ in range(int(round(0.02 / dt))):
        stepper.step()
    assert stepper.first_bad_particle() == -1
    fraction = solid_fraction(stepper.psi[: len(ps)], ps.volume)
    assert fraction == pytest.approx(fd_reference, rel=0.03)


def test_dt_above_the_bound_is_refused_with_the_bound():
    bounds = bounds_of("mls_s4")
    assert choose_dt(0.9 * bounds.dt_max, bounds) == pytest.approx(0.9 * bounds.dt_max)
    with pytest.raises(ConfigError, match="above the stability bound"):
        choose_dt(1.1 * bounds.dt_max, bounds)


def test_growing_modes_are_refused_before_a_step():
    bounds = bounds_of("mls_s4")
    growing = type(bounds)(bounds.laplacian_dt, True, 3.0, bounds.heat, bounds.phase_field,
                           bounds.dt_max)
    with pytest.raises(NumericalError, match="grow at any dt"):
        choose_dt("auto", growing)
