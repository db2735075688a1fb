"""Property-based tests (hypothesis) of the approximation core on random particle clouds and
of the ghost construction on random star-shaped domains."""

import numpy as np
import pytest
from conftest import jittered_lattice
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sphpf.approx import FAMILIES, build_interpolants
from sphpf.boundary.ghosts import ghost_particles
from sphpf.geometry import shapes
from sphpf.operators import gradient
from sphpf.particles import DISTRIBUTIONS

FAST = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
# every family with each degree it takes up to the quadratics drawn here; SPH reproduces
# constants only (degree 0), an RBF without augmentation (degree 0) not even those
DEGREES = [(name, degree) for name in sorted(FAMILIES) for degree in FAMILIES[name].degrees
           if degree <= 2 and (degree > 0 or FAMILIES[name].degrees == (0,))]

clouds = st.tuples(st.integers(9, 12), st.floats(0.0, 0.45), st.integers(0, 2**31 - 1))


def interior(points, h):
    """Centres a support radius inside the cloud's box: full stencils, as ghosts give a run
    (a cloud's corner alone is a one-sided stencil, which the builder refuses by design)."""
    lower, upper = points.min(axis=0) + h, points.max(axis=0) - h
    return np.all((points >= lower) & (points <= upper), axis=1)


def centred_first(points, spacing, name):
    """The cloud with its interior points first: the difference form (Eq. 19) takes f_i
    from row i of the support points, so the centres must lead."""
    inside = interior(points, FAMILIES[name].default_h * spacing)
    return np.vstack([points[inside], points[~inside]]), int(inside.sum())


def build(name, points, n_centers, spacing, degree, gamma=0.1):
    return build_interpolants(name, points[:n_centers], points,
                              FAMILIES[name].default_h * spacing,
                              volume=np.full(len(points), spacing**2), degree=degree,
                              gamma=1.0 if name == "rbf_imq" else gamma)


def grad(interp, f):
    out = np.empty((2, interp.n_centers))
    gradient(f, interp.indptr, interp.indices, interp.dN, out)
    return out


@pytest.mark.parametrize("name,degree", DEGREES)
@FAST
@given(cloud=clouds, coefficients=st.lists(st.floats(-2, 2), min_size=6, max_size=6))
def test_gradient_reproduces_polynomials_of_the_family_degree(name, degree, cloud,
                                                              coefficients):
    n, jitter, seed = cloud
    points, spacing = jittered_lattice(n, jitter, seed)
    points, k = centred_first(points, spacing, name)
    interp = build(name, points, k, spacing, degree)
    centers = points[:k]
    assert k > 0
    assert np.isfinite(interp.N).all() and np.isfinite(interp.dN).all()
    c = np.asarray(coefficients) * np.array([1] + [degree >= 1] * 2 + [degree >= 2] * 3)
    x, y = points.T
    cx, cy = centers.T
    f = c[0] + c[1] * x + c[2] * y + c[3] * x * x + c[4] * x * y + c[5] * y * y
    exact = np.array([c[1] + 2 * c[3] * cx + c[4] * cy, c[2] + c[4] * cx + 2 * c[5] * cy])
    scale = max(np.abs(c).sum(), 1e-3)
    assert np.abs(grad(interp, f) - exact).max() / scale < 1e-7
    sums = np.add.reduceat(interp.N, interp.indptr[:-1])
    np.testing.assert_allclose(sums, 1.0, atol=1e-9)  # partition of unity (Eq. 18)


# Generic clouds (jitter >= 0.05): on an exact lattice, points sit exactly at the support
# radius, where the truncated Gaussian of sph_gauss jumps (W(h) = e^-9 W(0), not 0) and
# rounding decides a weight of 1e-7. RBF-GE at gamma 1: near its flat limit (gamma 0.1) the
# local systems amplify the rotation's rounding to 1e-4 in the weights.
@pytest.mark.parametrize("name", sorted(FAMILIES))
@FAST
@given(cloud=st.tuples(st.integers(9, 12), st.floats(0.05, 0.45), st.integers(0, 2**31 - 1)),
       angle=st.floats(0, 2 * np.pi), shift=st.tuples(st.floats(-50, 50),
                                                                    st.floats(-50, 50)))
def test_weights_are_invariant_under_rotation_and_translation(name, cloud, angle, shift):
    n, jitter, seed = cloud
    points, spacing = jittered_lattice(n, jitter, seed)
    points, k = centred_first(points, spacing, name)
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    moved = points @ rotation.T + np.asarray(shift)
    degree = FAMILIES[name].default_degree
    a, b = (build(name, cloud, k, spacing, degree, gamma=1.0) for cloud in (points, moved))
    assert np.array_equal(a.indptr, b.indptr) and np.array_equal(a.indices, b.indices)
    np.testing.assert_allclose(b.N, a.N, atol=1e-8)
    # derivatives turn with the cloud: grad' = R grad
    scale = np.abs(a.dN).max()
    np.testing.assert_allclose(b.dN, rotation @ a.dN, atol=1e-8 * scale)


def star_domain(radii, centre=(0.0, 0.0)):
    """A spline outline through points at equal angles and the given radii (star-shaped)."""
    angles = 2 * np.pi * np.arange(len(radii)) / len(radii)
    outline = np.column_stack([np.cos(angles), np.sin(angles)]) * np.asarray(radii)[:, None]
    return shapes.spline_with_cavity((outline + centre).tolist(), None)


@FAST
@given(radii=st.lists(st.floats(1.6, 2.0), min_size=5, max_size=9),
       distribution=st.sampled_from(["lattice", "random"]), seed=st.integers(0, 1000))
def test_ghosts_of_random_star_shaped_domains_lie_outside_along_outward_normals(
        radii, distribution, seed):
    domain = star_domain(radii)
    spacing = 0.1
    kwargs = {"seed": seed, "jitter": 0.3} if distribution == "random" else {}
    p = DISTRIBUTIONS[distribution](domain, spacing, **kwargs)
    ghosts = ghost_particles(p)
    assert np.array_equal(ghosts.parent, np.flatnonzero(p.is_boundary))
    assert np.isfinite(ghosts.x).all() and np.isfinite(ghosts.normal).all()
    assert np.allclose(np.linalg.norm(ghosts.normal, axis=1), 1.0)
    assert not domain.contains(ghosts.x).any()
    parent = p.x[ghosts.parent]
    np.testing.assert_allclose(np.linalg.norm(ghosts.x - parent, axis=1), spacing)
    assert not domain.contains(parent + 0.05 * spacing * ghosts.normal).any()
    assert domain.contains(parent - 0.05 * spacing * ghosts.normal).all()
