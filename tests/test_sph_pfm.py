"""The particle solver (Eqs. 37-38) against the finite-difference baseline on one box."""

import dataclasses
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
from sphpf.solvers import sph_pfm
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


def _seed_run(family, substeps, t_end=0.02, ops=None, T0=None):
    ps, lattice_ops = lattice_operators(family)
    ops = lattice_ops if ops is None else ops
    bounds = bounds_of(family)
    # the same end time for every substep count: dt = t_end / steps under the bound
    steps = int(np.ceil(t_end / choose_dt("auto", bounds, substeps=substeps)))
    centre = LENGTH / 2
    r = np.hypot(ps.x[:, 0] - centre, ps.x[:, 1] - centre)
    psi0 = 0.5 * (1.0 - np.tanh((r - 0.1) / 0.02))
    T0 = np.zeros(len(ps)) if T0 is None else T0
    stepper = Stepper(ops, KobayashiParams(), psi0, T0, t_end / steps, substeps=substeps)
    for _ in range(steps):
        stepper.step()
    return ps, psi0, stepper


def test_sub_cycled_heat_keeps_the_total_latent_heat():
    """Each of k substeps adds K dpsi / k (Eq. 38): without diffusion (zero Laplacian
    weights) T - T0 = K (psi - psi0) at every particle, whatever k."""
    _, ops = lattice_operators("mls_s4")
    still = dataclasses.replace(ops, laplacian=np.zeros_like(ops.laplacian))
    ps, psi0, stepper = _seed_run("mls_s4", 3, t_end=0.005, ops=still)
    n = len(ps)
    change = stepper.psi[:n] - psi0
    assert np.abs(change).max() > 0.1  # the seed moved
    np.testing.assert_allclose(stepper.T[:n], KobayashiParams().latent_heat * change,
                               rtol=0, atol=1e-13)


@pytest.mark.parametrize("substeps", [2, 3])
def test_sub_cycled_heat_matches_the_plain_step(substeps):
    """k heat substeps let psi step k times longer. Measured solid fraction at t = 0.02 on
    this lattice (MLS-S4, plain dt 7.5e-5, a fast early growth): -0.84 % with 2 substeps
    (dt 1.5e-4), -0.99 % with 3 (dt 1.7e-4, near the phase field's bound 1.9e-4), the
    first-order time error of psi; the tolerance, 1.5 %, allows 1.5x that."""
    ps, _, plain = _seed_run("mls_s4", 1)
    _, _, cycled = _seed_run("mls_s4", substeps)
    n = len(ps)
    ratio = solid_fraction(cycled.psi[:n], ps.volume) / solid_fraction(plain.psi[:n], ps.volume)
    assert cycled.first_bad_particle() == -1
    assert abs(ratio - 1.0) < 0.015


def test_auto_substeps_let_psi_step_at_its_own_bound():
    bounds = bounds_of("mls_s4")
    k = bounds.substeps_for("auto")
    assert bounds.heat * (k - 1) < bounds.phase_field <= bounds.heat * k
    assert bounds.limit(k) == pytest.approx(bounds.phase_field)
    assert bounds.limit(1) == bounds.dt_max
    with pytest.raises(ConfigError, match="above the stability bound"):
        choose_dt(1.01 * bounds.phase_field, bounds, substeps=k)


def _cut_seed(ps, cut=1e-3):
    """The lattice seed with its tails set to the bulk values: most rows start flat."""
    centre = LENGTH / 2
    psi0 = 0.5 * (1.0 - np.tanh((np.hypot(*(ps.x - centre).T) - 0.1) / 0.02))
    return np.where(psi0 < cut, 0.0, np.where(psi0 > 1.0 - cut, 1.0, psi0))


def _flat_fraction(ops, values):
    """Rows whose two-ring neighbourhood holds their own bulk value, from the CSR pattern
    (``values``: domain and ghost points; a ghost counts as not flat)."""
    n = ops.n_domain
    rows = np.repeat(np.arange(n), np.diff(ops.indptr))

    def all_over_rows(pair_ok):
        bad = np.bincount(rows, weights=~pair_ok, minlength=n)
        return bad == 0

    own = values[:n]
    level = np.isin(own, (0.0, 1.0)) & all_over_rows(values[ops.indices] == own[rows])
    level = np.concatenate([level, np.zeros(ops.n_points - n, dtype=bool)])
    return float(np.mean(level[:n] & all_over_rows(level[ops.indices])))


def test_flat_bulk_rows_take_the_same_step_bit_for_bit(monkeypatch):
    """The bulk shortcut (heat only where psi and its neighbours' products are flat at 0 or
    1) is exact: against the same stepper with no bulk value (every row through the full
    sums), psi and T agree bit for bit after 3 steps in which 74 % to 33 % of the rows were
    flat (with no tolerance the tails spread over the support, 2.5 spacings, a step)."""
    ps, ops = lattice_operators("mls_s4")
    psi0 = _cut_seed(ps)
    dt = choose_dt("auto", bounds_of("mls_s4"))
    shortcut = Stepper(ops, KobayashiParams(), psi0, np.zeros(len(ps)), dt)
    assert _flat_fraction(ops, shortcut.psi) > 0.5  # the shortcut carries most rows
    for _ in range(3):
        shortcut.step()
    monkeypatch.setitem(sph_pfm.WELLS, "kobayashi", (np.nan, np.nan))  # never equal
    full = Stepper(ops, KobayashiParams(), psi0, np.zeros(len(ps)), dt)
    for _ in range(3):
        full.step()
    assert _flat_fraction(ops, shortcut.psi) > 0.25
    np.testing.assert_array_equal(shortcut.psi, full.psi)
    np.testing.assert_array_equal(shortcut.T, full.T)


def test_bulk_tolerance_keeps_the_latent_heat_and_moves_the_front_by_its_size():
    """Snapping psi within the tolerance of 0 or 1 books the latent heat of the change made:
    without diffusion T - T0 = K (psi - psi0) at every particle to round-off. With diffusion
    the solid fraction after 0.02 moves by less than 1e-6 relative at tolerance 1e-9 (the
    default job's tip moves by 3e-10, measured), while the bulk grows (values snapped)."""
    ps, ops = lattice_operators("mls_s4")
    n = len(ps)
    centre = LENGTH / 2
    psi0 = 0.5 * (1.0 - np.tanh((np.hypot(*(ps.x - centre).T) - 0.1) / 0.02))
    still = dataclasses.replace(ops, laplacian=np.zeros_like(ops.laplacian))
    dt = choose_dt("auto", bounds_of("mls_s4"))
    stepper = Stepper(still, KobayashiParams(), psi0, np.zeros(n), dt, bulk_tolerance=1e-3)
    for _ in range(60):
        stepper.step()
    snapped = np.isin(stepper.psi[:n], (0.0, 1.0)) & ~np.isin(psi0, (0.0, 1.0))
    assert snapped.sum() > n // 4
    np.testing.assert_allclose(stepper.T[:n], KobayashiParams().latent_heat *
                               (stepper.psi[:n] - psi0), rtol=0, atol=1e-13)
    runs = {}
    for tolerance in (0.0, 1e-9):
        stepper = Stepper(ops, KobayashiParams(), psi0, np.zeros(n), dt,
                          bulk_tolerance=tolerance)
        for _ in range(int(0.02 / dt)):
            stepper.step()
        runs[tolerance] = stepper
    exact, snapping = runs[0.0].psi[:n], runs[1e-9].psi[:n]
    # the growing seed fills most of this small box: 10 % bulk left, none without snapping
    assert np.isin(snapping, (0.0, 1.0)).mean() > 0.05 > np.isin(exact, (0.0, 1.0)).mean()
    ratio = solid_fraction(snapping, ps.volume) / solid_fraction(exact, ps.volume)
    assert abs(ratio - 1.0) < 1e-6
    assert np.abs(snapping - exact).max() < 1e-6


def test_bulk_tolerance_out_of_range_is_refused():
    _, ops = lattice_operators("mls_s4")
    with pytest.raises(ConfigError, match="solver.bulk_tolerance"):
        Stepper(ops, KobayashiParams(), np.zeros(ops.n_domain), np.zeros(ops.n_domain), 1e-6,
                bulk_tolerance=0.2)


def test_flat_blocks_take_the_same_step_bit_for_bit_on_the_disk(monkeypatch):
    """On Morton-ordered mesh particles (the default job's disk, coarse) whole blocks are
    level and flat (sphpf.solvers.bulk): their rows skip every look, and psi and T still agree
    bit for bit with the full sums after 3 steps; the snapped run (bulk_tolerance 1e-9)
    keeps its blocks flat."""
    from conftest import composed

    from sphpf.discretization.build import discretize

    config = composed("particles.spacing=0.05", "kernel=mls_s4", base=())
    disc = discretize(config, 0.05)
    x, n = disc.particles.x, disc.ops.n_domain
    params = KobayashiParams()
    dt = choose_dt("auto", step_bounds(disc.ops, params, disc.spectrum()))
    psi0 = 0.5 * (1.0 - np.tanh((np.hypot(*(x - x.mean(axis=0)).T) - 0.4) / 0.02))
    psi0 = np.where(psi0 < 1e-3, 0.0, np.where(psi0 > 1.0 - 1e-3, 1.0, psi0))

    def flat_blocks(stepper):
        blocks, level = stepper._blocks, stepper._block_level
        rows = np.repeat(np.arange(blocks.count), np.diff(blocks.indptr))
        unlevel_neighbours = np.bincount(rows, weights=level[blocks.indices] == 0,
                                         minlength=blocks.count)
        return float(np.mean((level != 0) & (unlevel_neighbours == 0) & ~blocks.reads_ghost))

    runs = {}
    for wells, tolerance in (((0.0, 1.0), 0.0), ((np.nan, np.nan), 0.0), ((0.0, 1.0), 1e-9)):
        monkeypatch.setitem(sph_pfm.WELLS, "kobayashi", wells)
        stepper = Stepper(disc.ops, params, psi0, np.zeros(n), dt, bulk_tolerance=tolerance)
        flat = []
        for _ in range(3):
            stepper.step()
            flat.append(flat_blocks(stepper))
        runs[wells, tolerance] = stepper, flat
    (shortcut, flat), (full, none), (snapped, flat_snapped) = runs.values()
    # flat blocks: 50, 46 and 30 % (the tails spread; the wall's blocks read ghosts)
    assert min(flat) > 0.25 and max(none) == 0.0 and min(flat_snapped) >= min(flat)
    np.testing.assert_array_equal(shortcut.psi, full.psi)
    np.testing.assert_array_equal(shortcut.T, full.T)
