"""Scene pfhub_bm3 (PFHub benchmark 3, Karma-Rappel): the initial free energy against an
independent quadrature of the analytic initial condition, the energy's decrease, and the two
solvers' tips on one reduced case."""

import math

import numpy as np
import pytest
from conftest import composed
from scipy.integrate import quad

from sphpf import ConfigError
from sphpf.io import load
from sphpf.models.karma_rappel import KarmaRappelParams
from sphpf.runner import run, validate

P = KarmaRappelParams()
R = 8.0


def chemical(phi, U):
    """f_chem of PFHub's text, written out here again (not the library's)."""
    return -phi**2 / 2 + phi**4 / 4 + P.coupling * U * phi * (1 - 2 * phi**2 / 3 + phi**4 / 5)


def exact_free_energy(length):
    """F(t = 0) of phi = tanh((R - r) / (sqrt 2 W0)), U = Delta on [0, L]^2, by quadrature.

    grad phi = -sech^2(s) / (sqrt 2 W0) e_r with s = (R - r) / (sqrt 2 W0), so theta is the
    polar angle + pi and a(n) = 1 + eps4 cos(4 alpha). Both parts are radial: F = L^2 f_liquid
    + int_0^{pi/2} int_0^{r_max} [W^2 |grad phi|^2 / 2 + f_chem - f_liquid] r dr dalpha, the
    integrand decays like (1 - phi^2)^2 ~ exp(-2 sqrt 2 (r - R) / W0): below 1e-16 beyond
    r_max = R + 14 W0 < L."""
    f_liquid = chemical(-1.0, P.undercooling)
    r_max = R + 14 * P.W0
    assert r_max < length

    def phi(r):
        return math.tanh((R - r) / (math.sqrt(2) * P.W0))

    def grad2(r):
        return (1 - phi(r) ** 2) ** 2 / (2 * P.W0**2)

    angular = quad(lambda a: (P.W0 * (1 + P.eps4 * math.cos(4 * a))) ** 2, 0, math.pi / 2)[0]
    gradient = angular * quad(lambda r: 0.5 * grad2(r) * r, 0, r_max, points=[R], limit=200)[0]
    bulk = math.pi / 2 * quad(lambda r: (chemical(phi(r), P.undercooling) - f_liquid) * r, 0,
                              r_max, points=[R], limit=200)[0]
    return length**2 * f_liquid + gradient + bulk, f_liquid


def bm3(tmp_path, *overrides):
    path = run(composed("scene=pfhub_bm3", "kernel=mls_s4", *overrides), tmp_path)
    return load(path)


def initial_error(tmp_path, spacing, *solver, length=24.0):
    """Relative error of the run's F(t = 0) excess over the liquid's ``L^2 f_liquid`` (the
    interface and the seed: the part the discretization has to get right; the liquid's is
    exact for any quadrature) against :func:`exact_free_energy` (-246.4 for L = 24)."""
    ds = bm3(tmp_path, f"geometry.length={length}", f"particles.spacing={spacing}", "steps=0",
             *solver)
    exact, f_liquid = exact_free_energy(length)
    excess = exact - length**2 * f_liquid
    assert float(ds.solid_fraction[0]) == pytest.approx(float(ds.solid_area[0]) / length**2)
    return (float(ds.free_energy[0]) - length**2 * f_liquid) / excess - 1.0


def test_initial_free_energy_matches_quadrature_particles(tmp_path):
    # measured: 0.15 % at spacing 0.8 (0.03 % at 0.4)
    assert abs(initial_error(tmp_path, 0.8)) < 0.005


def test_initial_free_energy_converges_fd(tmp_path):
    # measured: 0.15 % at 0.8, 0.04 % at 0.4 (second order: a ratio near 4)
    coarse = initial_error(tmp_path / "coarse", 0.8, "+method=fd9")
    fine = initial_error(tmp_path / "fine", 0.4, "+method=fd9")
    assert abs(coarse) < 0.005
    assert abs(fine) < abs(coarse) / 2.5


REDUCED = ("geometry.length=32", "particles.spacing=0.8", "t_end=20", "output.every=25")


@pytest.fixture(scope="module")
def reduced(tmp_path_factory):
    return {method: bm3(tmp_path_factory.mktemp(method), *REDUCED, *extra)
            for method, extra in (("particles", ()), ("fd", ("+method=fd9",)))}


def test_free_energy_does_not_increase(reduced):
    for ds in reduced.values():
        F = ds.free_energy.values
        assert len(F) > 10
        assert np.all(np.diff(F) <= 1e-9 * np.abs(F[:-1]))
        assert ds.attrs["status"] == "completed"


def test_fd_and_particles_agree_on_the_tip(reduced):
    """Both levels, at t = 20 (interpolated: the two solvers' dt differ); the tip has moved
    more than 9 W0 from the seed, so 2 % is a tenth of the distance grown."""
    t = 20.0
    tips = {}
    for method, ds in reduced.items():
        assert float(ds.t[-1]) >= t
        tips[method] = {level: float(np.interp(t, ds.t.values, ds[level].values))
                        for level in ("tip_phi0", "tip_phi05")}
    for level in ("tip_phi0", "tip_phi05"):
        assert tips["fd"][level] - R > 9.0
        assert tips["particles"][level] == pytest.approx(tips["fd"][level], rel=0.02)


def test_contour_is_one_ordered_line_from_axis_to_axis(reduced):
    for ds in reduced.values():
        x, y = ds.contour_x.values, ds.contour_y.values
        line = np.column_stack([x, y])
        assert not np.isnan(line).any()  # one line
        steps = np.hypot(*np.diff(line, axis=0).T)
        spacing = 0.8
        assert steps.max() < 2 * spacing  # ordered: consecutive vertices are neighbours
        # it runs from the y axis to the x axis: the end nearer the y axis has x within half
        # a cell of 0 (FD's values sit at cell centres, 0.4 in; the particles' on the axis:
        # measured 0.4 and 0.0), the other end y likewise, each a tip's length along its
        # axis (the quarter seed's arms along x and y: 18.1 W0 at t = 20)
        on_y_axis, on_x_axis = sorted([line[0], line[-1]], key=lambda end: end[0])
        assert on_y_axis[0] <= 0.5 * spacing + 1e-9 and on_y_axis[1] > 9.0 + R
        assert on_x_axis[1] <= 0.5 * spacing + 1e-9 and on_x_axis[0] > 9.0 + R


@pytest.mark.parametrize(("override", "match"), [
    ("model=kobayashi", "model = 'kobayashi' is not allowed for scene=pfhub_bm3"),
    ("geometry=disk", "geometry = 'disk' is not allowed"),
    ("geometry.origin=[1.0,0.0]", "geometry.origin"),
    ("scene.radius=-1", "scene.radius"),
    ("model.eps4=0.2", "model.eps4 must be in"),
])
def test_bad_input_names_the_key(override, match):
    size = [] if override.startswith("geometry=") else ["geometry.length=32"]
    with pytest.raises(ConfigError, match=match):
        validate(composed("scene=pfhub_bm3", *size, override))


def test_scene_alone_composes_the_benchmark():
    """``scene=pfhub_bm3`` brings PFHub's model, domain and lattice particles with it."""
    config = composed("scene=pfhub_bm3", base=())
    assert config.model.name == "karma_rappel"
    assert (config.model.W0, config.model.tau0, config.model.eps4, config.model.diffusivity,
            config.model.undercooling) == (1.0, 1.0, 0.05, 10.0, -0.3)
    assert config.geometry.name == "square" and config.geometry.length == 960.0
    assert list(config.geometry.origin) == [0.0, 0.0]
    assert config.particles.distribution == "lattice" and config.scene.radius == 8.0
