"""The narrow band (``narrow_band=on``): the latent heat's way back is conservative, a band
run agrees with the full run, a band too narrow for its interface is refused, its margin
stays open."""

import numpy as np
import pytest
from conftest import composed

from sphpf import ConfigError
from sphpf.discretization import band
from sphpf.discretization.build import discretize
from sphpf.io import load
from sphpf.runner import run, validate
from sphpf.scenes.dendrite import initial_psi
from sphpf.solvers.band import deposit_latent, interpolate_rows

# a seed in a square of side 2: the arms stay clear of the walls up to t = 0.02
SMALL = ["scene=seed", "geometry.length=2.0", "kernel=mls_s4", "t_end=0.02", "output.every=20"]
BAND = ["particles.spacing=0.04", "narrow_band=on", "narrow_band.spacing=0.02"]


def test_latent_heat_returns_to_the_domain_exactly():
    """sum_d V_d dT_d = K sum_b V_b dpsi_b to round-off, with the ghosts folded in."""
    config = validate(composed(*SMALL, *BAND))
    disc = discretize(config)
    lattice = band.make_lattice(disc.domain, 0.02, 5)
    psi, _, _ = initial_psi(config, disc.domain, lattice.points())
    sets = band.band_sets(lattice, psi, 1e-3, 8.0, 1.5, 2)
    rows = band.new_transfer_rows(lattice)
    points = np.vstack([disc.particles.x, disc.ghosts.x])
    volume = np.concatenate([disc.particles.volume, disc.particles.volume[disc.ghosts.parent]])
    built = band.ensure_rows(rows, lattice, sets.active, disc.particles.x, points,
                             disc.ops.ghost_map(), volume, disc.particles.spacing)
    assert built == len(sets.active) > 100
    # a second call builds nothing: rows are cached by lattice key
    assert band.ensure_rows(rows, lattice, sets.active, disc.particles.x, points,
                            disc.ops.ghost_map(), volume, disc.particles.spacing) == 0
    n = len(disc.particles)
    dpsi = np.random.default_rng(0).uniform(-0.2, 1.0, len(sets.active))
    dT = np.zeros(n)
    K, V_b = 1.8, 0.02**2
    deposit_latent(dpsi, sets.active, rows.row_of, rows.index, rows.weight, K * V_b,
                   1.0 / disc.particles.volume, dT)
    released = K * V_b * dpsi.sum()
    assert abs(disc.particles.volume @ dT - released) < 1e-13 * abs(released)
    # and Eq. 34 with the same rows reproduces a linear temperature exactly
    T = disc.particles.x @ np.array([0.3, -0.7]) + 1.0
    out = np.empty(len(sets.active))
    interpolate_rows(T, sets.active, rows.row_of, rows.index, rows.weight, out)
    exact = lattice.points(sets.active) @ np.array([0.3, -0.7]) + 1.0
    assert np.abs(out - exact).max() < 1e-8


@pytest.fixture(scope="module")
def band_and_full(tmp_path_factory):
    full = load(run(composed(*SMALL, "particles.spacing=0.02"), tmp_path_factory.mktemp("f")))
    banded = load(run(composed(*SMALL, *BAND), tmp_path_factory.mktemp("b")))
    return banded, full


def test_band_run_agrees_with_the_full_run(band_and_full):
    """Measured: tip +0.49 %, solid fraction -0.97 % at t = 0.02 (band 0.02 on domain
    particles 0.04 against the full run at 0.02, MLS-S4)."""
    banded, full = band_and_full
    assert banded.attrs["status"] == "completed"
    tip_b, tip_f = float(banded.tip_distance[-1]), float(full.tip_distance[-1])
    sf_b, sf_f = float(banded.solid_fraction[-1]), float(full.solid_fraction[-1])
    assert abs(tip_b / tip_f - 1) < 0.01
    assert abs(sf_b / sf_f - 1) < 0.02
    # the latent heat released on the band is what the domain particles received (up to
    # the non-symmetric heat operator's drift of the mean)
    released, gained = banded.latent_released.values[-1], banded.heat_gained.values[-1]
    assert abs(gained - released) < 1e-4 * released


def test_band_margin_stays_open_and_psi_bounded(band_and_full):
    banded, _ = band_and_full
    assert banded.band_rebuilds.values[-1] >= 2
    assert np.all(banded.band_margin.values > 0)
    assert banded.psi_min.min() > -0.1 and banded.psi_max.max() < 1.1
    assert np.all(np.diff(banded.band_particles.values) >= 0)  # a growing seed
    # ragged snapshots: one slice of band_x/band_y/band_psi per band_snapshot
    assert int(banded.band_count.sum()) == banded.sizes["band_node"]
    assert rebuilds_per_step(banded) <= 0.1


def rebuilds_per_step(ds):
    return ds.band_rebuilds.values[-1] / ds.attrs["steps"]


@pytest.mark.parametrize("key, value", [("narrow_band.half_width", 0.6),
                                        ("narrow_band.spacing", 0.04),
                                        ("narrow_band.refinement", "gauss")])
def test_a_band_too_narrow_or_too_coarse_is_refused(key, value):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        overrides = [item for item in BAND if not item.startswith(key + "=")]
        validate(composed(*SMALL, *overrides, f"{key}={value}"))
