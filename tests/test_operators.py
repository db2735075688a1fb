"""Brookshaw Laplacian (Eq. 22), its variable-coefficient form (DESIGN note 2) and the
sparse-matrix form, against exact solutions and convergence orders."""

import numpy as np
import pytest
import scipy.sparse as sp
from conftest import bare_cloud_h

from sphpf.approx import FAMILIES, build_interpolants
from sphpf.lattice import square_lattice
from sphpf.operators import (
    brookshaw_weights,
    folded_laplacian,
    laplacian,
    laplacian_matrix,
    laplacian_variable,
    laplacian_weights,
    row_spread,
)


def lattice_operator(name, n, gamma=0.01):
    points = square_lattice(0.0, 1.0, n)
    spacing = 1.0 / (n - 1)
    interp = build_interpolants(name, points, points, FAMILIES[name].default_h * spacing,
                                volume=np.full(len(points), spacing**2), gamma=gamma)
    weights = np.empty_like(interp.N)
    brookshaw_weights(points, points, interp.indptr, interp.indices, interp.dN, weights)
    # interior: the full support lies inside the lattice
    margin = FAMILIES[name].default_h * spacing * 1.01
    inner = np.all((points > margin) & (points < 1 - margin), axis=1)
    return points, interp, weights, inner


@pytest.mark.parametrize(
    "name,gamma,tolerance",
    [("rbf_ge", 1.0, 1e-8), ("rbf_imq", 1.0, 1e-8), ("mls_s3", None, 1e-8),
     ("mls_s4", None, 1e-8),
     # near-flat: condition ~1e14 after the basis reduction; the rounding of the lattice
     # coordinates breaks the stencil symmetry Brookshaw's exactness rests on to ~1e-4
     ("rbf_ge", 0.01, 1e-3)],
)
def test_laplacian_of_quadratic_exact_on_symmetric_stencils(name, gamma, tolerance):
    """Linear reproduction plus the lattice's symmetry make Eq. 22 exact on quadratics."""
    points, interp, weights, inner = lattice_operator(name, 21, gamma or 0.01)
    x, y = points.T
    f = 2.0 * x * x - 0.5 * y * y + 3.0 * x * y + x
    out = np.empty(len(points))
    laplacian(f, interp.indptr, interp.indices, weights, out)
    np.testing.assert_allclose(out[inner], 3.0, atol=tolerance * 3.0)


@pytest.mark.parametrize("name", ["rbf_ge", "mls_s4", "sph_cubic"])
def test_variable_form_with_unit_coefficient_is_eq22(name):
    points, interp, weights, _ = lattice_operator(name, 15)
    f = np.sin(points[:, 0] * 3) * np.cos(points[:, 1] * 2)
    plain = np.empty(len(points))
    variable = np.empty(len(points))
    laplacian(f, interp.indptr, interp.indices, weights, plain)
    laplacian_variable(f, np.ones(len(points)), interp.indptr, interp.indices, weights, variable)
    np.testing.assert_allclose(variable, plain, rtol=1e-13, atol=1e-10)
    matrix = laplacian_matrix(interp.indptr, interp.indices, weights, len(points))
    np.testing.assert_allclose(matrix @ f, plain, rtol=1e-12, atol=1e-9)


def test_variable_coefficient_converges_at_second_order():
    """div(c grad f) for c = 1 + x y / 2 and f = sin(2x) cos(y) on lattice interiors."""
    errors, spacings = [], []
    for n in (21, 41, 81):
        points, interp, weights, inner = lattice_operator("mls_s4", n)
        x, y = points.T
        f = np.sin(2 * x) * np.cos(y)
        c = 1.0 + 0.5 * x * y
        fx, fy = 2 * np.cos(2 * x) * np.cos(y), -np.sin(2 * x) * np.sin(y)
        exact = c * (-5.0 * f) + 0.5 * y * fx + 0.5 * x * fy
        out = np.empty(len(points))
        laplacian_variable(f, c, interp.indptr, interp.indices, weights, out)
        errors.append(np.abs(out - exact)[inner].max())
        spacings.append(1.0 / (n - 1))
    order = np.polyfit(np.log(spacings), np.log(errors), 1)[0]
    assert order == pytest.approx(2.0, abs=0.25)


@pytest.mark.parametrize("name", sorted(FAMILIES))
def test_corrected_weights_are_exact_for_quadratics_on_jittered_particles(name, jittered):
    """Including the one-sided stencils at the edges of the particle set, where Eq. 22 is
    not even consistent."""
    points, spacing = jittered
    interp = build_interpolants(name, points, points, bare_cloud_h(name) * spacing,
                                volume=np.full(len(points), spacing**2))
    x, y = points.T
    f = 2.0 * x * x - 0.5 * y * y + 3.0 * x * y + x - 4.0 * y
    out = np.empty(len(points))
    plain = np.empty(len(points))
    laplacian(f, interp.indptr, interp.indices,
              laplacian_weights(points, points, interp, "corrected"), out)
    laplacian(f, interp.indptr, interp.indices,
              laplacian_weights(points, points, interp, "brookshaw"), plain)
    np.testing.assert_allclose(out, 3.0, atol=1e-8)
    assert np.abs(plain - 3.0).max() > 1.0  # the uncorrected operator is far off here


@pytest.mark.parametrize("name", ["rbf_imq", "mls_s4"])
def test_correction_vanishes_on_symmetric_stencils(name):
    points, interp, weights, inner = lattice_operator(name, 15)
    corrected = laplacian_weights(points, points, interp, "corrected")
    rows = np.repeat(np.arange(len(points)), np.diff(interp.indptr))
    inner_pairs = inner[rows]
    scale = np.abs(weights[inner_pairs]).max()
    np.testing.assert_allclose(corrected[inner_pairs], weights[inner_pairs], atol=1e-9 * scale)


def test_sph_correction_is_the_same_at_every_interior_particle():
    """Normalized SPH on a lattice misses Eq. 22's second moment a little (the kernel's
    discretization error, 2.5e-4 of the weights here): the correction is not zero, but the
    same on every interior stencil, and it makes the interior operator exact for quadratics."""
    points, interp, weights, inner = lattice_operator("sph_cubic", 15)
    corrected = laplacian_weights(points, points, interp, "corrected")
    interior_rows = np.flatnonzero(inner)
    stencils = np.array([corrected[interp.indptr[i]:interp.indptr[i + 1]] for i in interior_rows])
    plain = np.array([weights[interp.indptr[i]:interp.indptr[i + 1]] for i in interior_rows])
    scale = np.abs(stencils).max()
    assert np.ptp(stencils, axis=0).max() < 1e-9 * scale
    assert np.abs(stencils - plain).max() > 1e-6 * scale  # far above rounding
    x, y = points.T
    out = np.empty(len(points))
    laplacian(x * x + 2 * y * y, interp.indptr, interp.indices, corrected, out)
    np.testing.assert_allclose(out[inner], 6.0, rtol=1e-9)


def test_corrected_laplacian_converges_on_jittered_particles():
    from conftest import jittered_lattice

    errors, spacings = [], []
    for n in (16, 31, 61):
        points, spacing = jittered_lattice(n=n)
        interp = build_interpolants("mls_s4", points, points, 2.5 * spacing)
        weights = laplacian_weights(points, points, interp, "corrected")
        x, y = points.T
        out = np.empty(len(points))
        laplacian(np.sin(2 * x) * np.cos(y), interp.indptr, interp.indices, weights, out)
        errors.append(np.abs(out + 5.0 * np.sin(2 * x) * np.cos(y)).max())
        spacings.append(spacing)
    order = np.polyfit(np.log(spacings), np.log(errors), 1)[0]
    assert order > 0.9  # quadratic exactness on irregular stencils: first order at least


def test_row_spread_is_one_for_a_positive_stencil_and_counts_negative_weights():
    # the 1D three-point Laplacian: positive off-diagonal weights, spread 1
    n = 6
    lap = sp.diags([np.ones(n - 1), -2 * np.ones(n), np.ones(n - 1)], [-1, 0, 1]).tocsr()
    lap[0, 0] = lap[n - 1, n - 1] = -1.0  # zero-flux ends
    np.testing.assert_allclose(row_spread(lap), 1.0)
    # the fourth-order five-point stencil (-1, 16, -30, 16, -1) / 12: spread 34 / 30
    wide = sp.diags([-np.ones(n - 2), 16 * np.ones(n - 1), -30 * np.ones(n), 16 * np.ones(n - 1),
                     -np.ones(n - 2)], [-2, -1, 0, 1, 2]).tocsr() / 12.0
    assert row_spread(wide)[2] == pytest.approx(34.0 / 30.0)


def test_folded_laplacian_maps_ghost_weights_onto_their_sources():
    # two domain points and one ghost valued 2 x (point 1) - (point 0)
    indptr, indices = np.array([0, 2, 4]), np.array([1, 2, 0, 2])
    weights = np.array([1.0, 3.0, 2.0, 5.0])
    ghosts = sp.csr_matrix(np.array([[-1.0, 2.0]]))
    folded = folded_laplacian(indptr, indices, weights, ghosts, 2).toarray()
    values = np.array([0.3, -1.1])
    everything = np.r_[values, ghosts @ values]
    direct = [sum(w * (everything[j] - values[i]) for w, j in
                  zip(weights[indptr[i]:indptr[i + 1]], indices[indptr[i]:indptr[i + 1]],
                      strict=True)) for i in range(2)]
    np.testing.assert_allclose(folded @ values, direct)
