"""The narrow band (``narrow_band=on``): the latent heat's way back is conservative, a band
run agrees with the full run, a band too narrow for its interface is refused, its margin
stays open."""

import numpy as np
import pytest
from conftest import composed, report_module

from sphpf import ConfigError
from sphpf.discretization import band, band_rows, band_stencil
from sphpf.discretization.build import discretize
from sphpf.io import load
from sphpf.runner import run, validate
from sphpf.scenes.dendrite import initial_psi
from sphpf.solvers.band import deposit_latent, interpolate_rows
from sphpf.solvers.band_kernels import DEPOSIT_CHUNKS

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
    rows, transfer = band_rows.transfer_rows(lattice, disc)
    assert transfer(sets.active) == len(sets.active) > 100
    assert transfer(sets.active) == 0  # a second call builds nothing: cached by lattice key
    n = len(disc.particles)
    dpsi = np.random.default_rng(0).uniform(-0.2, 1.0, len(sets.active))
    dT = np.zeros(n)
    K = 1.8
    deposited = deposit_latent(dpsi, sets.active, rows.row_of, rows.index, rows.weight, K,
                               lattice.volume, 1.0 / disc.particles.volume, dT,
                               np.zeros((DEPOSIT_CHUNKS, n)))
    released = K * lattice.volume[sets.active] @ dpsi
    assert abs(disc.particles.volume @ dT - released) < 1e-13 * abs(released)
    assert deposited == pytest.approx(released, rel=1e-13)
    # the chunked parallel scatter against numpy's unbuffered one, row by row
    r = rows.row_of[sets.active]
    share = (K * lattice.volume[sets.active] * dpsi)[:, None] * rows.weight[r]
    expected = np.zeros(n)
    np.add.at(expected, rows.index[r], share / disc.particles.volume[rows.index[r]])
    np.testing.assert_allclose(dT, expected, rtol=1e-12, atol=1e-15 * np.abs(expected).max())
    # and Eq. 34 with the same rows reproduces a linear temperature exactly
    T = disc.particles.x @ np.array([0.3, -0.7]) + 1.0
    out = np.empty(len(sets.active))
    interpolate_rows(T, sets.active, rows.row_of, rows.index, rows.weight, out)
    exact = lattice.points(sets.active) @ np.array([0.3, -0.7]) + 1.0
    assert np.abs(out - exact).max() < 1e-8


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """A full run at 0.02 and a band run (``sweep/0``), their result paths."""
    full = run(composed(*SMALL, "particles.spacing=0.02"), tmp_path_factory.mktemp("f"))
    sweep = tmp_path_factory.mktemp("sweep")
    banded = run(composed(*SMALL, *BAND), sweep / "0")
    return banded, full


@pytest.fixture(scope="module")
def band_and_full(runs):
    return load(runs[0]), load(runs[1])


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


def test_u_on_the_band_agrees_with_the_full_run(tmp_path, band_and_full):
    """``narrow_band.fine_heat``: T stepped on the band's nodes too, the domain particles as
    without it. Measured at t = 0.02 against the full run at 0.02: tip -0.41 %, solid
    fraction -0.50 % (without it: +0.47 %, +1.00 %); the domain particles' balance stays."""
    _, full = band_and_full
    fine = load(run(composed(*SMALL, *BAND, "narrow_band.fine_heat=true"), tmp_path))
    assert fine.attrs["status"] == "completed" and fine.attrs["fine_heat"] == "on"
    assert fine.attrs["fine_heat_substeps"] >= 2  # the band's heat bound is the tighter
    assert abs(float(fine.tip_distance[-1]) / float(full.tip_distance[-1]) - 1) < 0.01
    assert abs(float(fine.solid_fraction[-1]) / float(full.solid_fraction[-1]) - 1) < 0.01
    released, gained = fine.latent_released.values[-1], fine.heat_gained.values[-1]
    assert abs(gained - released) < 1e-4 * released
    assert fine.psi_min.min() > -0.1 and fine.psi_max.max() < 1.1


def test_u_on_the_band_is_refused_where_the_conductivity_varies():
    with pytest.raises(ConfigError, match=r"narrow_band\.fine_heat"):
        validate(composed(*SMALL, *BAND, "narrow_band.fine_heat=true",
                          "model.conductivity_solid=0.5"))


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
                                        ("narrow_band.refinement", "voronoi"),
                                        ("narrow_band.psi_dt_safety", 0),
                                        ("narrow_band.psi_dt_safety", 1.5),
                                        ("narrow_band.kernel", "rbf_gauss"),
                                        # the full-domain stepper's keys, which the band
                                        # would ignore
                                        ("solver.heat_substeps", 3),
                                        ("solver.weights", "float32"),
                                        ("solver.bulk_tolerance", 0.0)])
def test_a_band_too_narrow_or_too_coarse_is_refused(key, value):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        overrides = [item for item in BAND if not item.startswith(key + "=")]
        validate(composed(*SMALL, *overrides, f"{key}={value}"))


# --------------------------------------------------------------------------- walls
# Band nodes past a wall or inside a cavity are ghosts valued at their mirror points; each
# case: box 1.2 (the spline's own 6 x 6 outline), domain particles 0.04, band 0.02.
WALL = ["geometry.length=1.2", "particles.spacing=0.04", "kernel=mls_s4", "output.every=20",
        "narrow_band=on", "narrow_band.spacing=0.02"]
WALL_CASES = {
    "seed_at_wall": ["scene=seed", "scene.centre=[0.05,0.6]", "t_end=0.03"],
    "merging_seeds": ["scene=multi_seed", "scene.centres=[[0.42,0.6],[0.78,0.6]]",
                      "t_end=0.04"],
    "planar": ["scene=planar", "t_end=0.03"],
    "square_with_hole": ["scene=multi_seed", "geometry=square_with_hole",
                         "geometry.hole_radius=0.2", "scene.centres=[[0.6,0.33],[0.87,0.6]]",
                         "t_end=0.03"],
    "spline_with_cavity": ["scene=multi_seed", "geometry=spline_with_cavity",
                           "particles.spacing=0.08", "scene.centres=[[3.0,2.02],[4.15,2.9]]",
                           "t_end=0.02"],
}


# The seed at the wall's band run is mirror-symmetric about y = 0.6 up to round-off in the
# lattice's coordinates and the rows that carry T to the band and the latent heat back:
# measured 1.2e-10 relative between the arms along the wall at t = 0.03 (1.4e-9 on the
# isotropic stencil, test_band_stencil). 1e-7 leaves two orders for that round-off; an
# anisotropy axis off by 1e-4 rad (4e-5 between the arms) fails it.
BAND_MIRROR_TOLERANCE = 1e-7


def test_a_mode_6_dendrite_grows_six_arms_on_the_band(tmp_path):
    """test_dendrite's mode-6 crystal with psi on the band (0.02 on domain particles 0.04).
    Measured: arms 0.6758 (along x) and 0.6746, +0.17 %; the mirror pairs agree to the
    band's round-off (BAND_MIRROR_TOLERANCE)."""
    from test_dendrite import MODE_6, assert_six_arms

    ds = load(run(composed(*MODE_6, *BAND), tmp_path))
    assert ds.attrs["narrow_band"] == "on"
    assert_six_arms(ds, BAND_MIRROR_TOLERANCE)
    assert_band_sane(ds)


def test_a_node_on_a_curved_wall_mirrors_onto_the_wall():
    """The hole of radius 0.5 at (3, 3) passes through lattice nodes at spacing 0.02 ((3.3,
    2.6): 0.3^2 + 0.4^2 = 0.5^2). The exact circle puts such a node in the hole, its fine
    polyline 7e-7 outside it: the ghost mirrors 1.4e-6 into the hole, onto the wall, and
    takes MLS from the inside nodes next to it (linear fields exact), where it was refused
    as a feature thinner than the band's stencils. The near-wall volumes are those of
    every inside node measured."""
    from sphpf.discretization.components import build_domain

    domain = build_domain(composed("geometry=square_with_hole"))
    lattice = band.make_lattice(domain, 0.02, 5.0)
    points = lattice.points()
    node = np.flatnonzero(np.hypot(*(points - [3.3, 2.6]).T) < 1e-9)
    row = np.flatnonzero(lattice.ghost_ids == node[0])
    assert len(row) == 1
    linear = 0.4 + 1.3 * points[:, 0] - 0.7 * points[:, 1]
    assert (lattice.ghost_map @ linear)[row[0]] == pytest.approx(linear[node[0]], abs=1e-5)
    measured = band.node_volume(domain, points, lattice.inside, 0.02)
    assert np.array_equal(measured, lattice.volume)


def band_run(path, *overrides):
    """A WALL run; an override replaces WALL's key (the spline has no geometry.length)."""
    keys = {item.split("=", 1)[0] for item in overrides}
    spline = "geometry=spline_with_cavity" in overrides
    base = [item for item in WALL if item.split("=", 1)[0] not in keys
            and not (spline and item.startswith("geometry.length="))]
    return load(run(composed(*base, *overrides), path))


def assert_band_sane(ds, latent_heat=1.8):
    """Completed, psi bounded, margin open, and the latent heat balanced: released on the
    band = K x the band's solid gained (to round-off); received by the domain particles the
    same, up to the heat operator's drift of the mean (non-symmetric weights at the walls)."""
    assert ds.attrs["status"] == "completed"
    assert ds.psi_min.min() > -0.1 and ds.psi_max.max() < 1.1
    assert np.all(ds.band_margin.values > 0)
    released = ds.latent_released.values
    gained = latent_heat * (ds.band_solid.values - ds.band_solid.values[0])
    assert np.abs(released - gained).max() < 1e-10 * released[-1]
    assert abs(ds.heat_gained.values[-1] - released[-1]) < 5e-3 * released[-1]
    assert ds.solid_fraction[-1] > 1.5 * ds.solid_fraction[0]  # it grew


@pytest.mark.parametrize("case", list(WALL_CASES))
def test_band_runs_at_walls_and_cavities(case, tmp_path):
    ds = band_run(tmp_path, *WALL_CASES[case])
    assert_band_sane(ds)
    # the solid reached the wall or the cavity (the merging grains: their band did)
    assert float(ds.wall_gap[-1]) < (0.15 if case == "merging_seeds" else 0.04)
    if case == "seed_at_wall":  # zero flux: arms along the wall mirror-symmetric
        up, down = ds.tip_distance_arm.values[-1, [1, 3]]
        assert up == pytest.approx(down, rel=BAND_MIRROR_TOLERANCE)
    if case == "merging_seeds":  # two grains' bands merge into one solid
        assert solid_pieces(ds, 0) == 2 and solid_pieces(ds, -1) == 1


def solid_pieces(ds, snapshot):
    """Connected pieces of psi >= 0.5 among one band snapshot's nodes (8-neighbours)."""
    start, count = int(ds.band_start[snapshot]), int(ds.band_count[snapshot])
    x = np.column_stack([ds.band_x, ds.band_y])[start:start + count]
    solid = x[ds.band_psi.values[start:start + count] >= 0.5]
    # the band is a ring around the solid: its solid nodes connect across the ring only
    key = np.rint(solid / 0.02).astype(int)
    index = {tuple(k): i for i, k in enumerate(key)}
    parent = list(range(len(key)))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, (a, b) in enumerate(key):
        for da, db in ((1, 0), (0, 1), (1, 1), (1, -1)):
            j = index.get((a + da, b + db))
            if j is not None:
                parent[root(i)] = root(j)
    return len({root(i) for i in range(len(key))})


def test_a_seed_in_a_corner_is_a_quarter_of_a_seed_in_the_middle(tmp_path):
    """Zero flux on both walls: the corner seed of a box 0.6 grows as the middle seed of a
    box 1.2 (measured: tip 0.4508 against 0.4525, -0.4 %)."""
    corner = band_run(tmp_path / "c", "scene=seed", "geometry.length=0.6",
                      "scene.centre=[0.0,0.0]", "t_end=0.03")
    middle = band_run(tmp_path / "m", "scene=seed", "t_end=0.03")
    assert_band_sane(corner)
    assert float(corner.tip_distance[-1]) == pytest.approx(float(middle.tip_distance[-1]),
                                                           rel=0.01)
    arms = corner.tip_distance_arm.values[-1, :2]  # along the two walls
    assert arms[0] == pytest.approx(arms[1], rel=1e-6)


def test_report_compares_band_runs_with_the_full_run_and_draws_fig24(runs):
    """reports/narrow_band.py from result files: the band's difference to the full run, the
    0 / 45 degree difference and the Fig. 24 picture."""
    band_path, full_path = runs
    sweep = band_path.parent.parent
    rotated = load(run(composed(*SMALL, *BAND, "model.theta0=45"), sweep / "1"))
    report = report_module("narrow_band")
    out = report.main(str(sweep), [str(full_path.parent)], reference=1.0, times=(0.02,))
    text = out.read_text()
    banded, full = load(band_path), load(full_path)

    def tip(ds):
        return np.interp(0.02, ds.t.values, ds.tip_distance.values)

    assert f"{100 * (tip(banded) / tip(full) - 1):+.2f} %" in text
    turned = 100 * (tip(rotated) / tip(banded) - 1)
    assert "## Orientation" in text and f"{turned:+.2f} %" in text
    assert (out.parent / "narrow_band_fig24.png").exists()

    def solid(ds):
        return np.interp(0.02, ds.t.values, ds.solid_fraction.values)

    # the criteria: the largest |difference| of the theta0 = 0 run from its full run
    largest = max(abs(100 * (tip(banded) / tip(full) - 1)),
                  abs(100 * (solid(banded) / solid(full) - 1)))
    assert "## Accuracy criteria" in text and f"| {largest:.2f} % " in text
    rebuilds = int(banded.band_rebuilds[-1] + rotated.band_rebuilds[-1])
    assert f"Least squares over all {rebuilds} rebuilds" in text


def test_psi_steps_at_its_own_safety_inside_the_heat_step(tmp_path):
    """``narrow_band.psi_dt_safety``: psi at that fraction of its band bound, as many psi
    substeps per heat step as fit in scene.dt_safety (0.9) of the heat bound."""
    ds = load(run(composed(*SMALL, *BAND, "narrow_band.psi_dt_safety=0.3", "t_end=0.004"),
                  tmp_path))
    assert ds.attrs["status"] == "completed"
    dt_psi, substeps = ds.attrs["band_dt_psi"], ds.attrs["band_substeps"]
    assert dt_psi == pytest.approx(0.3 * ds.attrs["band_psi_dt_bound"], rel=1e-12)
    heat_limit = 0.9 * ds.attrs["dt_bound"]
    assert substeps >= 2 and substeps * dt_psi <= heat_limit < (substeps + 1) * dt_psi
    assert float(ds.dt) == pytest.approx(substeps * dt_psi, rel=1e-12)


def test_the_band_stencil_takes_its_own_kernel():
    """``narrow_band.kernel``: the band's stencil from that family at its registered
    support and degree, which are the ones its conf file gives (kernel=mls_s4)."""
    from sphpf.steppers.band_keys import band_kernel

    config = validate(composed(*SMALL, *BAND, "kernel=rbf_ge", "narrow_band.kernel=mls_s4"))
    own = composed(*SMALL).kernel  # SMALL's kernel is mls_s4
    kernel = band_kernel(config)
    assert config.kernel.family == "rbf_ge"
    assert (kernel.family, kernel.h, kernel.degree) == (own.family, own.h, own.degree)
    ours, theirs = (band_stencil.lattice_stencil(k, 0.02, 64, "isotropic")
                    for k in (kernel, own))
    np.testing.assert_array_equal(ours.laplacian, theirs.laplacian)
    np.testing.assert_array_equal(ours.dNdx, theirs.dNdx)


def test_the_dendrite_band_agrees_with_the_rbf_full_run(tmp_path):
    """``narrow_band=dendrite`` (U on the band, the isotropic MLS-S4 band stencil) under
    RBF-GE domain particles at 0.04 (the default job's setup), against the full RBF-GE run
    at 0.02 on the small case. Measured at t = 0.02: tip +0.45 %, solid fraction
    +0.58 %."""
    full = load(run(composed(*SMALL, "kernel=rbf_ge", "particles.spacing=0.02"),
                    tmp_path / "full"))
    banded = load(run(composed(*SMALL, "kernel=rbf_ge", "narrow_band=dendrite",
                               "particles.spacing=0.04", "narrow_band.spacing=0.02"),
                      tmp_path / "band"))
    assert banded.attrs["band_kernel"] == "mls_s4" and banded.attrs["fine_heat"] == "on"
    assert_band_sane(banded)
    tip = float(banded.tip_distance[-1]) / float(full.tip_distance[-1]) - 1
    solid = float(banded.solid_fraction[-1]) / float(full.solid_fraction[-1]) - 1
    assert abs(tip) < 0.01 and abs(solid) < 0.02
