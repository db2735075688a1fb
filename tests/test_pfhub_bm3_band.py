"""PFHub benchmark 3 on the narrow band (``scene=pfhub_bm3 narrow_band=on``): Karma-Rappel's
phi on band lattice nodes, U on coarser domain particles. The latent heat 1/2 dphi returns
to the domain exactly; on a reduced benchmark the band run agrees with the full-domain
particle run and with FD at the band's spacing; bad band keys are refused by name."""

import math

import numpy as np
import pytest
from conftest import composed

from sphpf import ConfigError
from sphpf.discretization import band, band_rows
from sphpf.discretization.build import discretize
from sphpf.io import load
from sphpf.models.karma_rappel import LATENT_FACTOR, KarmaRappelParams
from sphpf.runner import run, validate
from sphpf.scenes.pfhub_bm3 import initial_phi
from sphpf.solvers.band import band_schedule, deposit_latent, phase_of
from sphpf.solvers.band_kernels import DEPOSIT_CHUNKS

P = KarmaRappelParams()
# the reduced benchmark of tests/test_pfhub_bm3.py: the tip moves > 9 W0 by t = 20
REDUCED = ["scene=pfhub_bm3", "kernel=mls_s4", "geometry.length=32", "t_end=20",
           "output.every=25"]
BAND = ["particles.spacing=1.6", "narrow_band=on", "narrow_band.spacing=0.8"]


def test_latent_heat_returns_to_the_domain_exactly():
    """sum_d V_d dU_d = 1/2 sum_b V_b dphi_b to round-off, ghosts folded in, on the band
    sets of the quarter seed (built on (phi + 1) / 2)."""
    config = validate(composed(*REDUCED, *BAND))
    disc = discretize(config, 1.6)
    lattice = band.make_lattice(disc.domain, 0.8, 2.0 * config.kernel.h)
    phi = initial_phi(lattice.points(), 8.0, 1.0)
    width_cells = P.interface_width / 0.8
    sets = band.band_sets(lattice, phase_of(phi, P.name), 1e-3, 1.5 * width_cells,
                          0.5 * width_cells, config.kernel.h)
    # the band holds the diffuse interface: |phi| < 1 - 2 tol on no inactive inside node
    inactive = np.setdiff1d(np.flatnonzero(lattice.inside), sets.active)
    assert np.abs(phi[inactive]).min() > 1 - 2e-3
    rows, transfer = band_rows.transfer_rows(lattice, disc)
    assert transfer(sets.active) > 100
    dphi = np.random.default_rng(1).uniform(-0.5, 2.0, len(sets.active))
    dU = np.zeros(len(disc.particles))
    deposit_latent(dphi, sets.active, rows.row_of, rows.index, rows.weight, LATENT_FACTOR,
                   lattice.volume, 1.0 / disc.particles.volume, dU,
                   np.zeros((DEPOSIT_CHUNKS, len(dU))))
    released = 0.5 * lattice.volume[sets.active] @ dphi
    assert abs(disc.particles.volume @ dU - released) < 1e-13 * abs(released)


def test_schedule_steps_each_field_at_its_own_bound():
    # coarse heat particles: the heat step carries whole psi steps, within 2 / f
    dt_psi, k_psi, k_heat = band_schedule(0.07, 0.5, 0.226, 0.9)
    assert (dt_psi, k_heat) == (pytest.approx(0.063), 1)
    assert k_psi == 3 and k_psi * dt_psi <= 0.9 * 0.226
    # fine heat particles (D = 10 dominates): each psi step carries whole heat substeps
    # at the heat bound, the psi step shortened to fit under its own
    dt_psi, k_psi, k_heat = band_schedule(0.07, 0.02, 0.226, 0.9)
    assert (k_psi, k_heat) == (1, 3) and dt_psi == pytest.approx(3 * 0.9 * 0.02)
    assert dt_psi <= 0.9 * 0.07


@pytest.fixture(scope="module")
def reduced(tmp_path_factory):
    """The band run (domain particles 1.6, band 0.8), the full particle run and FD at 0.8."""
    cases = {"band": BAND, "full": ["particles.spacing=0.8"],
             "fd": ["particles.spacing=0.8", "+method=fd9"]}
    return {name: load(run(composed(*REDUCED, *extra), tmp_path_factory.mktemp(name)))
            for name, extra in cases.items()}


def at(ds, key, t=20.0):
    return float(np.interp(t, ds.t.values, ds[key].values))


def test_band_run_agrees_with_full_particles_and_fd(reduced):
    """Measured at t = 20: tip_phi0 18.27 (band) against 18.14 (full, +0.70 %) and 18.18
    (FD, +0.46 %), tip_phi05 +0.75 % / +0.12 %, solid area 252.5 against 251.9 and 249.5
    (+0.25 % / +1.21 %)."""
    banded = reduced["band"]
    assert banded.attrs["status"] == "completed" and banded.attrs["narrow_band"] == "on"
    assert banded.attrs["particles"] < reduced["full"].sizes["node"] / 3  # coarse heat
    for key in ("tip_phi0", "tip_phi05", "solid_area"):
        for other in ("full", "fd"):
            assert at(banded, key) == pytest.approx(at(reduced[other], key), rel=0.02), \
                (key, other)
    assert at(banded, "tip_phi0") - 8.0 > 9.0  # it grew: 2 % is a tenth of the growth
    # F (KR5) follows the solid area with a large factor (-lambda 8/15 per unit of latent
    # heat moved into the liquid): measured 656.36 against 671.33 (full, -2.23 %); FD is
    # itself 1.9 % from the full run. The band's difference is the coarse heat particles'
    # (deterministic): the stored -2.23 % to +-0.5 % of F, a quarter of it, so that a
    # change of the band's energy by a percent fails (at 6 % a change of 3.5 % passed)
    difference = at(banded, "free_energy") / at(reduced["full"], "free_energy") - 1
    assert difference == pytest.approx(-0.0223, abs=0.005)


def test_band_latent_balance_margin_and_bounds(reduced):
    ds = reduced["band"]
    released = ds.latent_released.values
    # released = 1/2 sum_b V_b dphi_b = the band's solid area gained, to round-off
    gained = ds.solid_area.values - ds.solid_area.values[0]
    assert np.abs(released - gained).max() < 1e-10 * released[-1]
    # the domain received it, up to the MLS heat operator's drift of the mean at the walls
    # (measured 0.22 %)
    assert abs(ds.heat_gained.values[-1] / released[-1] - 1) < 0.01
    assert ds.phi_min.min() > -1.1 and ds.phi_max.max() < 1.1
    assert np.all(ds.band_margin.values > 0)
    assert ds.band_rebuilds.values[-1] >= 1
    F = ds.free_energy.values  # (KR5) is a Lyapunov functional of (KR3)-(KR4)
    assert len(F) > 10 and np.all(np.diff(F) <= 1e-9 * np.abs(F[:-1]))
    assert np.all(np.diff(ds.band_particles.values) >= 0)  # a growing seed
    # the contour is one line from the y axis to the x axis, on the band's lattice
    line = np.column_stack([ds.contour_x.values, ds.contour_y.values])
    assert not np.isnan(line).any()
    assert np.hypot(*np.diff(line, axis=0).T).max() < 2 * 0.8


@pytest.mark.parametrize(("overrides", "key"), [
    (["narrow_band.spacing=2.0", "particles.spacing=4.0"], "narrow_band.spacing"),
    (["narrow_band.spacing=1.0", "particles.spacing=0.8"], "narrow_band.spacing"),
    (["narrow_band.half_width=0.9"], "narrow_band.half_width"),
    (["narrow_band.tol=0.6"], "narrow_band.tol"),
    (["solver=fd"], "narrow_band.enabled"),
])
def test_bad_band_keys_are_refused_by_name(overrides, key):
    names = {item.split("=", 1)[0] for item in overrides}
    base = [item for item in BAND if item.split("=", 1)[0] not in names]
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        validate(composed(*REDUCED, *base, *overrides))


def test_interface_width_is_the_profiles_10_90_width():
    """(phi + 1) / 2 goes from 0.1 to 0.9 across ``interface_width`` of the tanh profile."""
    x = np.linspace(-10, 10, 200001)
    phase = 0.5 * (np.tanh(x / (math.sqrt(2) * P.W0)) + 1)
    width = x[np.argmax(phase >= 0.9)] - x[np.argmax(phase >= 0.1)]
    assert width == pytest.approx(P.interface_width, abs=2e-4)


def test_wall_ghosts_beside_round_off_wall_nodes():
    """Spacing 0.6 on a side of 9.6 (as on 960): the last lattice column lies 1e-13 past
    the wall, so the ghosts below it mirror onto the wall within round-off; they are valued
    (rows summing to 1, the mirror of a smooth field), not refused."""
    config = validate(composed(*REDUCED, "geometry.length=9.6", "scene.radius=2",
                               "particles.spacing=1.2",
                               "narrow_band=on", "narrow_band.spacing=0.6"))
    domain = discretize(config, 1.2).domain
    lattice = band.make_lattice(domain, 0.6, 2.0 * config.kernel.h)
    sums = np.asarray(lattice.ghost_map.sum(axis=1)).ravel()
    assert len(sums) > 100 and np.abs(sums - 1).max() < 1e-12
    x = lattice.points()
    field = np.cos(x[:, 0] / 3) * np.cos(x[:, 1] / 3)  # even about both walls at 0
    ghosts = lattice.ghost_ids
    near = ghosts[(x[ghosts] > -1.3).all(axis=1) & (x[ghosts] < 1.3).all(axis=1)]
    mirrored = lattice.ghost_map @ field
    assert np.abs(mirrored[np.searchsorted(ghosts, near)] - field[near]).max() < 1e-3


def test_rkl2_steps_u_on_the_band_as_the_substeps_do(tmp_path):
    """``narrow_band.fine_heat_rkl2``: U on the band by RKL2 in fewer stages than Euler
    substeps where the band is fine against the heat particles (band 0.4 W0 over particles
    at 1.6 W0, D = 10: 7 substeps a phi step, 5 stages; the default 0.8 over 1.6 takes 4,
    where RKL2 would take as many). Its heat step is second order where the substeps are
    first, so both sit within the run's time error: the solid area and the tip at t = 3
    agree to 0.2 %, and phi stays in range."""
    short = ["scene=pfhub_bm3", "kernel=mls_s4", "geometry.length=16", "scene.radius=4",
             "t_end=3",
             "output.every=25", "particles.spacing=1.6", "narrow_band=on",
             "narrow_band.spacing=0.4", "narrow_band.fine_heat=true"]
    runs = {rkl2: load(run(composed(*short, f"narrow_band.fine_heat_rkl2={rkl2}"),
                           tmp_path / rkl2)) for rkl2 in ("false", "true")}
    substeps, stages = (int(runs["true"].attrs[key])
                        for key in ("fine_heat_substeps", "fine_heat_rkl2_stages"))
    assert runs["false"].attrs["fine_heat_rkl2_stages"] == 0
    assert 0 < stages < substeps and (stages**2 + stages - 2) / 4 >= substeps
    for name in ("solid_area", "tip_phi0"):
        plain, rkl2 = (float(runs[key][name][-1]) for key in ("false", "true"))
        print(f"{name}: {substeps} substeps {plain:.6g}, RKL2 {stages} stages {rkl2:.6g} "
              f"({rkl2 / plain - 1:+.2e}; loop {runs['false'].attrs['loop_seconds']:.1f} s "
              f"against {runs['true'].attrs['loop_seconds']:.1f} s)")
        assert rkl2 == pytest.approx(plain, rel=2e-3)
    assert runs["true"].phi_min.min() >= -1.0 - 1e-6
    assert runs["true"].phi_max.max() <= 1.0 + 1e-6
