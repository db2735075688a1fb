"""The moment-corrected operators of 3D lattice particles (``solver.stencil``,
:mod:`sphpf.discretization.moments3d`): every row of the octant's lattice with mirror ghosts
exact on the harmonic cubics / quartics (isotropic) or on all cubics / quartics (fourth),
checked on polynomials built here independently of the module's basis; the Laplacian's
Fourier symbol direction-free at O(k^4); the refusals."""

import itertools

import numpy as np
import pytest
from conftest import composed

from sphpf import ConfigError
from sphpf.discretization.build import discretize
from sphpf.discretization.moments3d import corrected, lattice_offsets
from sphpf.runner import validate

SPACING = 0.8
OCTANT = ["scene=kr_steady_tip", "geometry=octant", "geometry.length=4", "scene.radius=1.5",
          "narrow_band=off", "solver=sph_pfm", "particles=lattice", "kernel=mls_s4",
          f"particles.spacing={SPACING}", "t_end=1"]


@pytest.fixture(scope="module")
def octants():
    """The octant [0, 4]^3's discretization (6^3 particles, every one within 2.5 spacings
    of a wall or two or three) with each stencil."""
    config = composed(*OCTANT, base=())
    return {kind: discretize(config, stencil=kind)
            for kind in ("plain", "isotropic", "fourth", "isotropic_lap4")}


def applied(disc, f):
    """``(grad f_i, lap f_i)`` of the rows on the values of ``f`` at the rows' points
    (domain particles and ghosts at their own positions: the stencil's moments)."""
    ops, x = disc.ops, disc.particles.x
    values = f(np.vstack([x, disc.ghosts.x]))
    rows = np.repeat(np.arange(ops.n_domain), np.diff(ops.indptr))
    difference = values[ops.indices] - values[rows]
    grad = np.stack([np.bincount(rows, w * difference, ops.n_domain) for w in ops.derivatives()],
                    axis=1)
    return grad, np.bincount(rows, ops.laplacian * difference, ops.n_domain)


def null_vectors(count, seed=1):
    """Complex a = u + i v with u . v = 0, |u| = |v| (a . a = 0): (a . x)^n is harmonic."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        u, w = rng.normal(size=3), rng.normal(size=3)
        v = np.cross(u, w)
        out.append(u + 1j * v * np.linalg.norm(u) / np.linalg.norm(v))
    return out


def test_every_row_of_the_octant_is_a_full_lattice_stencil(octants):
    """Mirror ghosts complete each row near the walls: 81 points (the ball of 2.5 spacings)
    with the same offsets in every row."""
    disc = octants["plain"]
    ops = disc.ops
    offsets = lattice_offsets(disc.particles.x, np.vstack([disc.particles.x, disc.ghosts.x]),
                              ops.indptr, ops.indices, SPACING)
    assert set(np.diff(ops.indptr)) == {81}
    first = {tuple(o) for o in offsets[:81]}
    assert len(first) == 81
    assert all({tuple(o) for o in offsets[ops.indptr[i]:ops.indptr[i + 1]]} == first
               for i in range(ops.n_domain))


@pytest.mark.parametrize("kind", ["plain", "isotropic", "fourth"])
def test_quadratics_stay_exact(octants, kind):
    rng = np.random.default_rng(0)
    A, b = rng.normal(size=(3, 3)), rng.normal(size=3)
    A = A + A.T

    def f(x):
        return 0.5 * np.einsum("pi,ij,pj->p", x, A, x) + x @ b

    x = octants[kind].particles.x
    grad, lap = applied(octants[kind], f)
    assert np.abs(grad - (x @ A + b)).max() < 1e-10
    assert np.abs(lap - np.trace(A)).max() < 1e-10


def test_the_isotropic_rows_are_exact_on_harmonic_cubics_and_quartics(octants):
    """Re (a . x)^3 and Re (a . x)^4 with a . a = 0 (grad: 3 (a . x)^2 a; lap: 0); the
    plain MLS-S4 rows miss them by 1e-2 of the gradient's scale. isotropic_lap4's gradient
    rows are isotropic's."""
    errors = {}
    for kind in ("plain", "isotropic", "isotropic_lap4"):
        disc, worst = octants[kind], [0.0, 0.0]
        x = disc.particles.x
        for a in null_vectors(4):
            grad, _ = applied(disc, lambda p, a=a: np.real((p @ a) ** 3))
            exact = np.real(3.0 * (x @ a)[:, None] ** 2 * a[None, :])
            worst[0] = max(worst[0], np.abs(grad - exact).max() / np.abs(exact).max())
            _, lap = applied(disc, lambda p, a=a: np.real((p @ a) ** 4))
            worst[1] = max(worst[1], np.abs(lap).max() / np.abs(np.real((x @ a) ** 2)).max())
        errors[kind] = worst
    assert max(errors["isotropic"]) < 1e-10
    assert errors["isotropic_lap4"][0] < 1e-10
    assert min(errors["plain"]) > 1e-3


@pytest.mark.parametrize("kind", ["fourth", "isotropic_lap4"])
def test_the_fourth_order_rows_are_exact_on_every_cubic_and_quartic(octants, kind):
    """A random quartic (every monomial of degree <= 4) and its derivatives by hand: the
    fourth stencil's gradient and Laplacian, isotropic_lap4's Laplacian (its gradient misses
    the non-harmonic cubics)."""
    rng = np.random.default_rng(3)
    terms = [(e, rng.normal()) for e in itertools.product(range(5), repeat=3) if sum(e) <= 4]

    def f(x, degree=4):
        return sum(c * x[:, 0]**a * x[:, 1]**b * x[:, 2]**d for (a, b, d), c in terms
                   if a + b + d <= degree)

    def derivative(x, steps, degree=4):
        """d^n/dx_k^n of f's terms of degree <= ``degree``, ``steps`` = (k, n)."""
        axis, n = steps
        out = np.zeros(len(x))
        for e, c in terms:
            if sum(e) > degree or e[axis] < n:
                continue
            low = np.array(e)
            low[axis] -= n
            out += c * np.prod(np.arange(e[axis] - n + 1, e[axis] + 1)) * np.prod(x ** low, axis=1)
        return out

    disc = octants[kind]
    x = disc.particles.x
    grad, _ = applied(disc, lambda p: f(p, 3))
    exact = np.stack([derivative(x, (k, 1), 3) for k in range(3)], axis=1)
    gradient_error = np.abs(grad - exact).max() / np.abs(exact).max()
    assert gradient_error < 1e-10 if kind == "fourth" else gradient_error > 1e-4
    _, lap = applied(disc, f)
    exact = sum(derivative(x, (k, 2)) for k in range(3))
    assert np.abs(lap - exact).max() < 1e-10 * np.abs(exact).max()
    _, lap_plain = applied(octants["plain"], f)
    assert np.abs(lap_plain - exact).max() > 1e-3 * np.abs(exact).max()


def symbol_k4(disc, direction, k=0.2):
    """``(S(k n) + k^2) / k^4`` of an interior row's Laplacian (lattice units), its symbol
    S(k) = sum_j w_j (cos(k . d_j) - 1): the O(k^4) coefficient along ``n``."""
    ops, x = disc.ops, disc.particles.x
    i = int(np.argmin(np.linalg.norm(x - 2.0, axis=1)))
    rows = slice(ops.indptr[i], ops.indptr[i + 1])
    d = np.vstack([x, disc.ghosts.x])[ops.indices[rows]] - x[i]
    n = np.asarray(direction, float) / np.linalg.norm(direction)
    w = ops.laplacian[rows] * SPACING**2
    return ((np.cos(d / SPACING @ (k * n)) - 1.0) @ w + k * k) / k**4


def test_the_isotropic_laplacians_symbol_is_the_same_along_100_and_111(octants):
    """Plain MLS-S4: the O(k^4) coefficients along [100] and [111] differ in sign
    (measured -0.039 and +0.0006 at k = 0.2); isotropic: equal within 1 % (the rest is
    O(k^6), and it shrinks with k)."""
    plain = [symbol_k4(octants["plain"], n) for n in ([1, 0, 0], [1, 1, 1])]
    iso = [symbol_k4(octants["isotropic"], n) for n in ([1, 0, 0], [1, 1, 1])]
    assert abs(plain[0] / plain[1] - 1.0) > 1.0
    assert iso[0] == pytest.approx(iso[1], rel=0.01)
    small = [symbol_k4(octants["isotropic"], n, k=0.05) for n in ([1, 0, 0], [1, 1, 1])]
    assert abs(small[0] - small[1]) < abs(iso[0] - iso[1])


def test_the_3d_phase_fields_default_stencil_is_isotropic_lap4(tmp_path):
    """``solver.stencil=auto`` (the default) resolves to isotropic_lap4 on the 3D phase
    field's lattice particles, recorded in the result."""
    from sphpf.io import load
    from sphpf.runner import run

    ds = load(run(composed(*OCTANT, "output.plot=false", "scene.velocity_window=0.5",
                           "scene.record_interval=0.25", base=()), tmp_path))
    assert ds.attrs["stencil"] == "isotropic_lap4"


def test_the_correction_refuses_points_off_a_lattice():
    x = np.array([[0.0, 0.0, 0.0], [0.8, 0.0, 0.0], [0.0, 0.83, 0.0]])
    with pytest.raises(ConfigError, match=r"solver.stencil .* lattice particles") as refusal:
        lattice_offsets(x, x, np.array([0, 3, 6, 9]), np.array([0, 1, 2] * 3), 0.8)
    assert "\n" not in str(refusal.value)


def test_a_row_too_small_for_its_conditions_is_refused():
    """Seven points (the 7-point star) cannot hold the 16 conditions of a gradient row."""
    star = np.vstack([np.zeros(3), np.eye(3), -np.eye(3)])
    indptr = np.array([0, 7])
    with pytest.raises(ConfigError, match=r"solver.stencil = 'isotropic' .* moment "):
        corrected("isotropic", star, indptr, np.zeros((3, 7)), np.zeros(7), 1.0)


@pytest.mark.parametrize("overrides, message", [
    (["solver.stencil=sixth"], r"solver.stencil = 'sixth' is not allowed: auto or plain or "
                               r"isotropic or fourth or isotropic_lap4"),
    (["particles.jitter=0.1"],
     r"solver.stencil = 'auto' is not allowed: plain on particles that are not a lattice"),
    (["particles.jitter=0.1", "solver.stencil=fourth"],
     r"solver.stencil = 'fourth' is not allowed: plain on particles that are not a lattice"),
    (["geometry=square", "geometry.length=10", "solver.stencil=isotropic"],
     r"solver.stencil = 'isotropic' is not allowed: plain in 2D"),
])
def test_what_the_corrected_stencils_do_not_take_is_refused_in_one_line(overrides, message):
    with pytest.raises(ConfigError, match=message) as refusal:
        validate(composed(*OCTANT, *overrides, base=()))
    assert "\n" not in str(refusal.value)
