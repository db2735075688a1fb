"""The flat particle operators of a 3D discretization (:class:`sphpf.operators.ParticleOperators`
with its ``dNdz``): MLS-S4 on the box's lattice with its mirror ghosts, every row (the wall,
edge and corner rows with their ghosts among the neighbours) differentiating linear and
quadratic fields exactly (the family's degree 2), a cubic's error of the truncation's size,
against the fields' own derivatives at every point (domain and ghosts) as the truth."""

import numpy as np
import pytest
import scipy.sparse as sp
from conftest import composed

from sphpf.discretization.build import discretize
from sphpf.operators import gradient, laplacian
from sphpf.runner import validate


@pytest.fixture(scope="module")
def box():
    config = validate(composed("scene=heat", "geometry=box", "particles.spacing=0.1",
                               "kernel=mls_s4"))
    return discretize(config)


def derivatives(ops, f):
    """Eq. 19 with the operators' three rows of weights; the Laplacian of their weights."""
    grad = np.empty((3, ops.n_domain))
    gradient(f, ops.indptr, ops.indices, np.stack(ops.derivatives()), grad)
    lap = np.empty(ops.n_domain)
    laplacian(f, ops.indptr, ops.indices, ops.laplacian, lap)
    return grad, lap


def test_3d_operators_carry_a_third_derivative(box):
    ops = box.ops
    assert ops.dim == 3 and ops.dNdz.shape == ops.dNdx.shape == ops.laplacian.shape
    assert ops.n_points > ops.n_domain  # ghosts among the points


@pytest.mark.parametrize("degree", [1, 2])
def test_linear_and_quadratic_fields_are_differentiated_exactly(box, degree):
    points = np.vstack([box.particles.x, box.ghosts.x])
    x, y, z = points.T
    if degree == 1:
        f = 1.0 + 2.0 * x - 3.0 * y + 0.5 * z
        grad_exact = np.stack([np.full_like(x, 2.0), np.full_like(x, -3.0),
                               np.full_like(x, 0.5)])
        lap_exact = np.zeros_like(x)
    else:
        f = x * x - 2.0 * y * y + 3.0 * z * z + x * y - 2.0 * y * z + 0.5 * x * z + x
        grad_exact = np.stack([2 * x + y + 0.5 * z + 1, -4 * y + x - 2 * z,
                               6 * z - 2 * y + 0.5 * x])
        lap_exact = np.full_like(x, 2.0 - 4.0 + 6.0)
    n = box.ops.n_domain
    grad, lap = derivatives(box.ops, f)
    assert np.abs(grad - grad_exact[:, :n]).max() < 1e-9
    assert np.abs(lap - lap_exact[:n]).max() < 1e-8


def test_a_cubic_has_the_truncation_error_of_degree_two(box):
    """x^3 + y^3 + z^3: the gradient's error is O(s^2) (measured 0.0048 = 0.48 s^2 at
    s = 0.1: not zero, so a degree-3 claim would fail); the Laplacian is exact (1.5e-13):
    with the ghosts every row's stencil is the full symmetric lattice, so odd terms cancel."""
    points = np.vstack([box.particles.x, box.ghosts.x])
    n = box.ops.n_domain
    f = (points**3).sum(axis=1)
    grad, lap = derivatives(box.ops, f)
    grad_error = np.abs(grad - 3.0 * points[:n].T ** 2).max()
    lap_error = np.abs(lap - 6.0 * points[:n].sum(axis=1)).max()
    spacing = 0.1
    assert 0.1 * spacing**2 < grad_error < spacing**2
    assert lap_error < 1e-9



def folded_laplacian(disc):
    """The Laplacian as a matrix on the domain particles: the operators act on differences
    ``f_j - f_i`` (their diagonal is minus the row sum), the ghosts folded in by their map."""
    ops, n = disc.ops, disc.ops.n_domain
    full = sp.csr_matrix((ops.laplacian, ops.indices, ops.indptr), shape=(n, ops.n_points))
    return (full[:, :n] + full[:, n:] @ disc.ghosts.matrix
            - sp.diags(np.asarray(full.sum(axis=1)).ravel()))


def test_box_volumes_are_the_trapezoid_weights_in_which_the_heat_operator_conserves(box):
    """A lattice particle on a box face stands for half a cell per face (an eighth at a
    corner): the trapezoidal rule, exact for the box's volume. With the mirror ghosts taking
    their mirror particle's own value, the folded Laplacian is then conservative,
    ``V^T L = 0`` to round-off (the reflected field is periodic with period 2L, a wall
    particle once and an inside one twice in it). The truth is that argument; the check
    fails with every boundary particle at half a cell (2D's rule, O(1) here) and with
    interpolated mirror values (0.34 of the scale, the build before the change)."""
    x, volume = box.particles.x, box.particles.volume
    spacing = box.particles.spacing
    lower, upper = box.domain.bbox
    faces = ((np.abs(x - lower) < 1e-9) | (np.abs(x - upper) < 1e-9)).sum(axis=1)
    assert np.allclose(volume, spacing**3 * 0.5**faces, rtol=1e-12, atol=0)
    assert abs(volume.sum() - box.domain.area) < 1e-12 * box.domain.area
    assert np.all(np.diff(box.ghosts.matrix.indptr) == 1)  # each ghost: one lattice particle
    laplacian_matrix = folded_laplacian(box)
    scale = np.abs(box.ops.laplacian).max() * spacing**3
    assert np.abs(laplacian_matrix.T @ volume).max() < 1e-10 * scale
    half = np.where(faces > 0, 0.5, 1.0) * spacing**3
    assert np.abs(laplacian_matrix.T @ half).max() > 1e-2 * scale
