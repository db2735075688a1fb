"""Scene kr_steady_tip (the Karma-Rappel steady tip against sharp-interface theory): the
theory's numbers from their definitions, the tip measurements against exact shapes, the
refusals, and a reduced run's tip velocity against the stored value of the full study."""

import math

import numpy as np
import pytest
from conftest import composed

from sphpf import ConfigError
from sphpf.diagnostics import isocontour, tip_parabola
from sphpf.io import load
from sphpf.models.karma_rappel import KarmaRappelParams
from sphpf.runner import run, validate
from sphpf.scenes.kr_steady_tip import ivantsov_peclet, theory, window_velocity

CASE = KarmaRappelParams(diffusivity=2.0, undercooling=-0.55)


def test_the_case_numbers_of_the_literature():
    """lambda = 3.19, d0 = 0.2770 W0 (a_1 W0 / lambda), the Ivantsov P = 0.2569 of Delta =
    0.55 (Karma & Rappel 1998), so V = 0.0170 D / d0 and R = 2 D P / V."""
    assert CASE.coupling == pytest.approx(3.19, abs=5e-3)
    assert CASE.capillary_length == pytest.approx(0.8839 / 3.1913, rel=1e-4)
    assert ivantsov_peclet(-0.55) == pytest.approx(0.2569, abs=1e-4)
    # the 2D Ivantsov relation written out again: Delta = sqrt(pi P) e^P erfc(sqrt P)
    P = ivantsov_peclet(-0.3)
    assert math.sqrt(math.pi * P) * math.exp(P) * math.erfc(math.sqrt(P)) == \
        pytest.approx(0.3, rel=1e-12)
    expected = theory(CASE)
    assert expected["velocity"] == pytest.approx(0.1227, abs=1e-4)
    assert expected["radius"] == pytest.approx(8.37, abs=0.01)


@pytest.mark.parametrize("angle", [0.0, 45.0])
def test_parabola_fit_recovers_an_exact_parabola(angle):
    """The phi = 0 contour of ``s0 - n^2 / (2 R) - s`` (s along the angle) on a grid of
    spacing 0.4: the fitted R and apex within 0.2 %."""
    radius, apex = 8.37, 60.0
    a = math.radians(angle)
    x = np.arange(0.0, 90.0, 0.4)
    X, Y = np.meshgrid(x, x)
    s = X * math.cos(a) + Y * math.sin(a)
    n = -X * math.sin(a) + Y * math.cos(a)
    lines = isocontour(apex - n**2 / (2 * radius) - s, x, x, 0.0)
    fitted, s0, count = tip_parabola(lines, a, apex, 4.0)
    assert fitted == pytest.approx(radius, rel=2e-3)
    assert s0 == pytest.approx(apex, abs=2e-3 * radius)
    assert count > 20


def test_parabola_fit_of_a_circle_is_its_radius_to_the_fit_depths_order():
    """A circle of radius 8 is a parabola of radius 8 at its apex: the fit over a depth d
    misses by O(d / R) (s = R - n^2 / 2R - n^4 / 8R^3): the error halves with d, to 3 %
    at d = 0.5 (the scene's 4 W0 therefore reads the tip's curvature, not the Ivantsov
    parabola behind it: reports/kr_steady_tip.py shows R against the depth)."""
    x = np.arange(-20.0, 20.0, 0.1)
    X, Y = np.meshgrid(x, x)
    lines = isocontour(8.0 - np.hypot(X, Y), x, x, 0.0)
    errors = [tip_parabola(lines, 0.0, 8.0, depth)[0] / 8.0 - 1.0
              for depth in (4.0, 2.0, 1.0, 0.5)]
    assert abs(errors[-1]) < 0.03
    for coarse, fine in zip(errors[:-1], errors[1:], strict=True):
        assert coarse / fine == pytest.approx(2.0, rel=0.05)


def test_window_velocity_is_the_slope_of_the_window():
    t = np.arange(0.0, 300.0, 5.0)
    position = 3.0 + 0.12 * t
    velocity = window_velocity(t, position, 100.0)
    assert np.isnan(velocity[t < 100.0]).all()
    assert velocity[t >= 100.0] == pytest.approx(0.12, rel=1e-12)
    # a decelerating tip: a symmetric window's slope of a parabola is its velocity at the
    # window's centre, exactly
    velocity = window_velocity(t, 0.12 * t - 1e-4 * t**2, 100.0)
    centre = t[t >= 100.0] - 50.0
    assert velocity[t >= 100.0] == pytest.approx(0.12 - 2e-4 * centre, rel=1e-10)


@pytest.mark.parametrize("overrides, key", [
    (["model.theta0=30"], "model.theta0"),
    (["scene.fit_depth=0"], "scene.fit_depth"),
    (["scene.velocity_window=5"], "scene.velocity_window"),
    (["t_end=50"], "t_end"),
    (["narrow_band=off"], "narrow_band"),
    (["model=kobayashi"], "model"),
])
def test_bad_keys_are_refused_by_name(overrides, key):
    with pytest.raises(ConfigError, match=key):
        validate(composed("scene=kr_steady_tip", *overrides, base=()))


# The reduced case: band 0.8 W0 in a 120 W0 box to t = 300 (about 10 s), U on the band and
# the isotropic band stencil (the scene's defaults). Its V(300), the slope over t = 200-300,
# is the study's band-0.8 runs' (400 W0 box, heat 1.6; reports/results/kr_steady_tip) at
# t = 300 (interpolated between its records): the box shrunk to 120 moved it by -0.034 %
# (theta0 = 0) and -0.009 % (45), measured. The tolerance, 0.2 %, is about six times the
# larger: a change of the method that moves the tip by more fails it (the plain stencil's
# V(300) is 2.5 % higher).
REDUCED = ["scene=kr_steady_tip", "narrow_band.spacing=0.8", "geometry.length=120",
           "t_end=300"]
STUDY_V_300 = {0: 0.0183432, 45: 0.0184207}
REDUCED_TIP_RADIUS = {0: 5.2846, 45: 5.2110}  # W0, the reduced run at t = 300, measured


@pytest.mark.parametrize("theta0", [0, 45])
def test_reduced_run_tip_velocity_matches_the_full_study(tmp_path, theta0):
    ds = load(run(composed(*REDUCED, f"model.theta0={theta0}", base=()), tmp_path))
    assert ds.attrs["status"] == "completed"
    d0_over_D = ds.attrs["capillary_length"] / 2.0
    measured = float(ds.tip_velocity.values[-1]) * d0_over_D
    print(f"theta0 = {theta0}: V d0 / D = {measured:.6f} against the study's "
          f"{STUDY_V_300[theta0]:.6f} ({measured / STUDY_V_300[theta0] - 1:+.3%})")
    assert measured == pytest.approx(STUDY_V_300[theta0], rel=2e-3)
    # the parabola fitted within 4 W0 of the tip reads the tip's own curvature, sharper than
    # the Ivantsov radius 8.37 (the study's finest band: 5.37 and 5.31 W0 when steady): the
    # reduced run's stored value at t = 300 to 1 %, which a change of the tip's shape or
    # of its fit by a few percent fails (0.5x-1.5x of 8.37 passed any of them)
    radius = float(ds.steady_tip_radius)
    assert radius == pytest.approx(REDUCED_TIP_RADIUS[theta0], rel=0.01)


def test_u_on_the_band_brings_coarse_heat_particles_to_the_fine_answer(tmp_path):
    """The reduced case with heat particles at 1.6 W0 (twice the band's spacing) against the
    same case with heat particles at the band's 0.8 W0, the independent truth here: U on
    the band (``narrow_band.fine_heat``, the scene's default) closes most of the gap
    (measured: +2.18 % without, -0.27 % with)."""
    velocity = {}
    for name, extra in {"coarse": ["narrow_band.fine_heat=false"], "fine": [],
                        "uniform": ["particles.spacing=0.8",
                                    "narrow_band.fine_heat=false"]}.items():
        ds = load(run(composed(*REDUCED, *extra, "cache.enabled=false", base=()),
                      tmp_path / name))
        assert ds.attrs["status"] == "completed"
        velocity[name] = float(ds.tip_velocity.values[-1])
        if name == "fine":
            assert ds.attrs["fine_heat"] == "on" and ds.attrs["fine_heat_substeps"] >= 1
    fine = velocity["fine"] / velocity["uniform"] - 1
    coarse = velocity["coarse"] / velocity["uniform"] - 1
    print(f"V against heat particles at 0.8: {coarse:+.3%} (U on particles at 1.6), "
          f"{fine:+.3%} (U on the band)")
    assert abs(fine) < 0.006
    assert abs(coarse) > 3 * abs(fine)


@pytest.mark.parametrize("angle", [0.0, 45.0])
def test_tip_shape_on_the_band_lattice_reads_only_the_box(angle):
    """TipShape on a lattice of the scene: the tip on the growth ray and the parabola's
    radius of a phi whose zero level inside the box [0, 80]^2 is the parabola
    s = 40 - n^2 / (2 R). Past the box (the ghost rows and the rows beyond) phi is noise in
    [-1, 1]: its contours would join the fit if TipShape read a node outside the box."""
    from sphpf.discretization import band
    from sphpf.discretization.build import discretize
    from sphpf.scenes.kr_steady_tip import TipShape

    config = validate(composed("scene=kr_steady_tip", "geometry.length=80",
                               "narrow_band.spacing=0.4", base=()))
    disc = discretize(config, 1.6)
    lattice = band.make_lattice(disc.domain, 0.4, 2.0 * config.kernel.h)
    x = lattice.points()
    a = math.radians(angle)
    s = x[:, 0] * math.cos(a) + x[:, 1] * math.sin(a)
    n = -x[:, 0] * math.sin(a) + x[:, 1] * math.cos(a)
    radius, apex = 8.37, 40.0
    phi = np.tanh((apex - n**2 / (2 * radius) - s) / math.sqrt(2.0))
    past = np.any((x < -1e-9) | (x > 80.0 + 1e-9), axis=1)
    assert past.sum() > 1000  # the ghost rows and beyond: two rows of nodes or more a side
    phi[past] = np.random.default_rng(0).uniform(-1.0, 1.0, past.sum())
    measured = TipShape(angle, 80.0, 4.0)(lattice, phi)
    assert measured["tip_position"] == pytest.approx(apex, abs=0.01)
    assert measured["tip_radius"] == pytest.approx(radius, rel=0.01)
