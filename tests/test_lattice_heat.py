"""The heat sweep of lattice particles as one stencil (:mod:`sphpf.solvers.lattice_heat`):
it is found on the Karma-Rappel scenes' box lattices with their mirror ghosts, it is the CSR
sweep to round-off there, and it is refused wherever the rows are not one stencil."""

import dataclasses

import numpy as np
import pytest
from conftest import composed

from sphpf.discretization.build import discretize
from sphpf.runner import validate
from sphpf.solvers import lattice_heat
from sphpf.solvers.band import heat_advance_uniform
from sphpf.solvers.lattice_heat import lattice_stencil
from sphpf.solvers.sph_pfm_kernels import fill_ghosts


def box_lattice(*overrides, spacing=0.8):
    config = validate(composed("scene=kr_steady_tip", "geometry.length=24",
                               f"particles.spacing={spacing}", *overrides,
                               base=("geometry=square", "particles=lattice")))
    return discretize(config, spacing)


def stencil_of(disc):
    ops = disc.ops
    return lattice_stencil(np.vstack([disc.particles.x, disc.ghosts.x]), ops.n_domain,
                           ops.indptr, ops.indices, ops.laplacian, disc.particles.spacing)


def sweeps(disc, stencil, seed=3):
    """One heat sweep of a smooth-plus-noise U by the CSR rows and by the stencil."""
    ops, n = disc.ops, disc.ops.n_domain
    x = disc.particles.x
    rng = np.random.default_rng(seed)
    T = np.zeros(ops.n_points)
    T[:n] = np.cos(0.3 * x[:, 0]) * np.sin(0.2 * x[:, 1]) + 0.1 * rng.standard_normal(n)
    fill_ghosts(T, n, ops.ghost_indptr, ops.ghost_indices, ops.ghost_weights)
    by_rows, by_stencil = np.zeros(ops.n_points), np.zeros(ops.n_points)
    heat_advance_uniform(T, n, ops.indptr, ops.indices.astype(np.int32), ops.laplacian, 0.05,
                         2.0, by_rows)
    lattice_heat.advance(stencil, T, ops.indptr, ops.indices.astype(np.int32), ops.laplacian,
                         0.05, 2.0, np.zeros(stencil.size), by_stencil)
    return T[:n], by_rows[:n], by_stencil[:n]


def test_mls_rows_at_the_mirror_walls_are_the_stencil_too():
    # only corner rows whose supports miss a corner ghost are not
    disc = box_lattice("kernel=mls_s4")
    stencil = stencil_of(disc)
    x, spacing = disc.particles.x, disc.particles.spacing
    assert (x[stencil.rows].min(axis=1) < 2 * spacing).sum() > 50
    length = x.max()
    corners = np.array([[0, 0], [0, length], [length, 0], [length, length]])
    to_corner = np.abs(x[stencil.other_rows][:, None, :] - corners).max(axis=2).min(axis=1)
    assert 0 < len(stencil.other_rows) < 0.05 * len(x)
    assert (to_corner < 3 * spacing).all()


@pytest.mark.parametrize("kernel", ["mls_s4", "sph_cubic"])
def test_the_stencil_sweep_is_the_csr_sweep_on_the_box_lattice(kernel):
    disc = box_lattice(f"kernel={kernel}")
    stencil = stencil_of(disc)
    assert stencil is not None
    assert len(stencil.offsets) >= 8  # a two-dimensional support, the centre excluded
    assert len(stencil.rows) >= 0.5 * len(disc.particles)
    T, by_rows, by_stencil = sweeps(disc, stencil)
    change = np.abs(by_rows - T).max()
    assert change > 1e-2  # the sweep does something
    assert np.abs(by_stencil - by_rows).max() < 1e-12 * change


def test_rows_that_differ_are_swept_over_their_csr_rows():
    disc = box_lattice()
    ops = disc.ops
    points = np.vstack([disc.particles.x, disc.ghosts.x])
    spacing = disc.particles.spacing
    full = lattice_stencil(points, ops.n_domain, ops.indptr, ops.indices, ops.laplacian,
                           spacing)
    row = int(full.rows[len(full.rows) // 2])
    # one weight of one row changed by 1e-6 of the largest: that row is no longer the stencil
    changed = ops.laplacian.copy()
    changed[ops.indptr[row] + 2] += 1e-6 * np.abs(ops.laplacian).max()
    stencil = lattice_stencil(points, ops.n_domain, ops.indptr, ops.indices, changed, spacing)
    assert row in stencil.other_rows and row not in stencil.rows
    assert len(stencil.rows) == len(full.rows) - 1
    altered = dataclasses.replace(ops, laplacian=changed)
    T, by_rows, by_stencil = sweeps(dataclasses.replace(disc, ops=altered), stencil)
    assert np.abs(by_stencil - by_rows).max() < 1e-12 * np.abs(by_rows - T).max()
    # a row that lacks one of the stencil's offsets
    keep = np.ones(len(ops.indices), dtype=bool)
    keep[ops.indptr[row] + 1] = False
    indptr = ops.indptr.copy()
    indptr[row + 1:] -= 1
    stencil = lattice_stencil(points, ops.n_domain, indptr, ops.indices[keep],
                              ops.laplacian[keep], spacing)
    assert row in stencil.other_rows


def test_no_stencil_off_a_lattice():
    disc = box_lattice()
    ops = disc.ops
    moved = np.vstack([disc.particles.x, disc.ghosts.x])
    moved[7] += 0.01 * disc.particles.spacing  # one particle off the lattice
    assert lattice_stencil(moved, ops.n_domain, ops.indptr, ops.indices, ops.laplacian,
                           disc.particles.spacing) is None


def test_no_stencil_where_near_flat_rbf_rows_differ_by_their_round_off():
    # RBF-GE at gamma 0.01: each row's solve is ill-conditioned, so rows of one lattice
    # patch agree only to about 1e-4 of the largest weight; the CSR rows stay the operator
    assert stencil_of(box_lattice("kernel=rbf_ge")) is None


def test_no_stencil_on_mesh_particles():
    config = validate(composed("geometry=disk", "particles=mesh", "particles.spacing=0.1",
                               "kernel=mls_s4"))
    disc = discretize(config, 0.1)
    assert stencil_of(disc) is None
