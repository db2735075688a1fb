"""The anisotropic flux's ghost values on the 2D particle solver (:func:`flux_reflection`): a
mirror reflects the flux ``F = (-a, b) = eps eps' (-psi_y, psi_x)``, so its normal component
is odd across a wall (``b`` across y = 0, ``a`` across x = 0), while psi, T and ``eps^2``
are even. The truth for a quadrant with the seed at its corner is the same run on the whole
square twice as wide with the seed at its centre (no wall near the dendrite)."""

import math

import numpy as np
import pytest
from conftest import composed

from sphpf.diagnostics import last_crossing
from sphpf.discretization.build import discretize
from sphpf.scenes import dendrite, pfhub_bm3
from sphpf.solvers.sph_pfm import Stepper, flux_reflection, step_bounds
from sphpf.steppers.particles import ParticleStepper

LENGTH, SPACING, T_END, RADIUS = 32.0, 0.8, 20.0, 8.0


def _built(length):
    config = composed("scene=pfhub_bm3", "kernel=mls_s4", f"geometry.length={length}",
                      f"particles.spacing={SPACING}", "boundary.ghosts=image")
    return config, discretize(config, SPACING)


def _axis_tip(x, phi):
    """The last crossing of phi = 0 along the row y = 0, x increasing."""
    row = np.flatnonzero(np.abs(x[:, 1]) < 1e-9)
    order = row[np.argsort(x[row, 0])]
    return last_crossing(x[order, 0], phi[order], 0.0)


@pytest.fixture(scope="module")
def runs():
    """PFHub benchmark 3's case (Karma-Rappel, eps4 = 0.05, U = -0.3) on lattice particles at
    0.8 W0 with image ghosts (the exact reflections of the near-wall particles) to t = 20:
    the quadrant [0, 32]^2 with the seed at (0, 0), and [0, 64]^2 with it at (32, 32), with
    the flux reflected and with it even (``reflection=None``, the code before)."""
    quadrant_config, quadrant = _built(LENGTH)
    _, full = _built(2.0 * LENGTH)
    params = pfhub_bm3.model_params(quadrant_config)
    dt = 0.9 * min(step_bounds(d.ops, params, d.spectrum()).dt_max for d in (quadrant, full))
    steps = math.ceil(T_END / dt)
    centre = np.array([LENGTH, LENGTH])
    xq, xf = quadrant.particles.x, full.particles.x
    lattice = {tuple(k): i for i, k in enumerate(np.round(xf / SPACING).astype(int))}
    match = np.array([lattice[tuple(k)] for k in np.round((xq + centre) / SPACING).astype(int)])
    result = {}
    for name, reflect in (("reflected", True), ("even", False)):
        phi = {}
        for key, disc, shift in (("quadrant", quadrant, 0.0), ("full", full, centre)):
            x = disc.particles.x
            stepper = Stepper(disc.ops, params, pfhub_bm3.initial_phi(x - shift, RADIUS,
                                                                       params.W0),
                              np.full(len(x), params.undercooling), T_END / steps,
                              reflection=flux_reflection(disc.ghosts, disc.domain)
                              if reflect else None)
            for _ in range(steps):
                stepper.step()
            phi[key] = stepper.psi[:len(x)].copy()
        quarter = phi["full"][match]  # the full run's quarter on the quadrant's particles
        volume = quadrant.particles.volume
        result[name] = {
            "tip": _axis_tip(xq, phi["quadrant"]) / _axis_tip(xq, quarter) - 1.0,
            "area": np.sum(volume * (phi["quadrant"] + 1)) / np.sum(volume * (quarter + 1)) - 1,
            "phi": float(np.max(np.abs(phi["quadrant"] - quarter)))}
    return result


def test_quadrant_run_is_the_full_runs_quarter(runs):
    """Measured (quadrant against the full run's quarter): with the flux reflected the tip on
    y = 0 within +8.8e-07, the solid area +1.3e-06, phi everywhere 9.5e-06; with it even
    (the code before) the tip -0.556 % (-5.558e-03), the area -2.79e-05, phi 6.1e-02."""
    reflected, even = runs["reflected"], runs["even"]
    print(reflected, even)
    assert abs(reflected["tip"]) < 1e-5
    assert abs(reflected["area"]) < 1e-5
    assert reflected["phi"] < 1e-4
    assert even["tip"] < -3e-3 and abs(even["area"]) > 1e-5 and even["phi"] > 1e-2


def test_reflection_on_the_square_and_a_curved_wall():
    """On the square, a ghost beyond an x side flips ``a`` (r0 = -1), beyond a y side ``b``
    (r2 = -1), beyond a corner both; on the disk ``R = I - 2 n n^T`` flips the normal and
    keeps the tangent. The driver's particle stepper takes them (the disk's mirror ghosts)."""
    _, quadrant = _built(LENGTH)
    r = flux_reflection(quadrant.ghosts, quadrant.domain)
    x = quadrant.ghosts.x
    beyond = (x < -1e-9) | (x > LENGTH + 1e-9)
    assert np.array_equal(r[:, 0], np.where(beyond[:, 0], -1.0, 1.0))
    assert np.array_equal(r[:, 2], np.where(beyond[:, 1], -1.0, 1.0))
    assert np.all(r[:, 1] == 0.0) and beyond[:, 0].any() and (beyond.all(axis=1)).any()

    config = composed("scene=seed", "geometry=disk", "geometry.radius=0.3",
                      "geometry.centre=[0.3,0.3]", "particles.spacing=0.03", "kernel=mls_s4",
                      "t_end=0.001")
    stepper = ParticleStepper(config, dendrite.problem(config))
    disc = stepper.disc
    r = stepper.solver._reflection
    assert np.array_equal(r, flux_reflection(disc.ghosts, disc.domain))
    n = disc.ghosts.normal
    t = np.column_stack([-n[:, 1], n[:, 0]])

    def apply(v):  # R v with R = [[r0, r1], [r1, r2]]
        return np.column_stack([r[:, 0] * v[:, 0] + r[:, 1] * v[:, 1],
                                r[:, 1] * v[:, 0] + r[:, 2] * v[:, 1]])

    assert np.allclose(apply(n), -n, atol=1e-12) and np.allclose(apply(t), t, atol=1e-12)
    assert not np.allclose(r[:, 1], 0.0)  # a curved wall mixes a and b


def test_ghost_coefficients_reflect_the_flux_vector():
    """``fill_ghost_coefficients``: a ghost's ``(c, a, b)`` from ``G`` with ``F = (-a, b)``
    taken to ``R F`` (``R = I - 2 n n^T``, n at 30 degrees), ``c`` mapped alone."""
    from sphpf.solvers.sph_pfm_kernels import fill_ghost_coefficients

    coef = np.array([[2.0, 0.3, -0.7], [4.0, 1.1, 0.5], [0.0, 0.0, 0.0]])
    n = np.array([math.cos(math.pi / 6), math.sin(math.pi / 6)])
    R = np.eye(2) - 2.0 * np.outer(n, n)
    reflection = np.array([[R[0, 0], R[0, 1], R[1, 1]]])
    weights = np.array([0.25, 0.75])
    fill_ghost_coefficients(coef, 2, np.array([0, 2]), np.array([0, 1]), weights, reflection)
    mapped = weights @ coef[:2]
    flux = R @ np.array([-mapped[1], mapped[2]])
    assert coef[2] == pytest.approx([mapped[0], -flux[0], flux[1]], abs=1e-15)
