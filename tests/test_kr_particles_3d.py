"""The Karma-Rappel model on 3D particles (:mod:`sphpf.solvers.sph_pfm3d`, ``scene=kr_steady_tip
geometry=octant solver=sph_pfm``): against the 3D FD baseline of the same case, the octant's
axis permutations with eps4 = 0, the stable dt from the operator's spectrum, the flux's ghost
signs, and the one-line refusals of what 3D particles do not take."""

import numpy as np
import pytest
from conftest import composed

from sphpf import ConfigError
from sphpf.diagnostics import last_crossing
from sphpf.io import load
from sphpf.runner import run, validate
from sphpf.solvers.sph_pfm3d import flux_signs

# the early growth of a corner seed of 5 W0 in a 16 W0 octant (Delta = 0.55, D = 2,
# eps4 = 0.05: the scene's 1998 case), to t = 10 tau0
CASE = ["scene=kr_steady_tip", "geometry=octant", "geometry.length=16", "scene.radius=5",
        "narrow_band=off", "t_end=10", "scene.record_interval=1", "scene.velocity_window=4",
        "output.plot=false"]
PARTICLES = ["solver=sph_pfm", "particles=lattice", "kernel=mls_s4"]
FD19 = ["solver=fd", "solver.laplacian=19"]


def result(tmp_path, name, *overrides):
    return load(run(composed(*CASE, *overrides, base=()), tmp_path / name))


def tip_at(ds, times):
    """The recorded tip (phi = 0 on the x axis) at ``times``, linear between records (each
    method records every whole number of its own steps nearest 1 tau0)."""
    return np.interp(times, ds.t.values, ds.tip_phi0.values)


def test_the_particles_tip_follows_the_19_point_grids_of_the_same_case(tmp_path):
    """Lattice particles (MLS-S4 with the default stencil, isotropic_lap4: the gradient
    rows isotropic, the Laplacian fourth order, :mod:`sphpf.discretization.moments3d`;
    mirror ghosts; nodes 0, s, ..., 16 W0) against the 19-point FD cells (centres (i + 1/2)
    s) of the same spacing s, octant, seed and undercooling, each at 0.9 of its own dt
    bound. Measured on this machine (tip of phi = 0 on the x axis at t = 10 tau0; V =
    (tip(10) - tip(6)) / 4 tau0):

    ========  ==========================  ==========================  ===========
    s (W0)    particles: tip, V           FD 19-pt: tip, V, dt        difference
    ========  ==========================  ==========================  ===========
    0.8       11.875, 0.5286              11.610, 0.5138, 0.0970      +2.3 %, +2.9 %
    0.4       11.943, 0.5337              11.861, 0.5280, 0.0263      +0.7 %, +1.1 %
    ========  ==========================  ==========================  ===========

    The grid's second-order extrapolation (11.945, 0.533) sits within 0.02 % and 0.1 % of
    the particles' 0.4 W0 values, so the 0.8 W0 difference is mostly the grid's own error
    there (-2.8 %, -3.5 %); the particles move by 0.57 % (tip) and 0.95 % (V) from 0.8 to
    0.4 W0 (with MLS-S4's plain weights: 11.943, 0.5355 at 0.8 and 11.962, 0.5353 at 0.4,
    their anisotropy 8 % too strong, ``benchmarks/particles3d_anisotropy.py``). The
    tolerances, 4 % on the tip and 6 % on V, hold the grid's error with a third to spare.
    The particles' tip must also lie within 1 % of their own 0.4 W0 value: the tip runs
    along the walls y = 0 and z = 0, where the flux's ghost signs act; with even flux ghosts
    (its normal component not reversed) the plain stencil's tip at t = 10 is 11.681
    (-2.3 %), which would still pass the comparison with the coarse grid. (9261 particles,
    152 steps, 9.5 s of loop at load 10; 8000 cells, 104 steps, 3.9 s; at 0.4: 68921
    particles, 578 steps, 148 s of loop and 116 s of build at load 10; 64000 cells, 381
    steps, 5.9 s; one Numba thread.)"""
    particles = result(tmp_path, "particles", *PARTICLES)
    fd = result(tmp_path, "fd", *FD19)
    assert particles.attrs["solver"] == "sph_pfm" and fd.attrs["solver"] == "fd"
    assert particles.attrs["particles"] == 21**3  # nodes 0, 0.8, ..., 16 on each axis
    (start_p, tip_p), (start_f, tip_f) = tip_at(particles, [6.0, 10.0]), tip_at(fd, [6.0, 10.0])
    assert tip_p == pytest.approx(tip_f, rel=0.04)
    assert (tip_p - start_p) / 4.0 == pytest.approx((tip_f - start_f) / 4.0, rel=0.06)
    assert tip_p > tip_f  # the grid lags at 0.8 W0 (its extrapolated limit: particles')
    assert tip_p == pytest.approx(11.943, rel=0.01)  # the particles' own 0.4 W0 tip
    assert float(particles.tip_phi0[0]) == pytest.approx(5.0, abs=0.02)  # the seed's radius
    assert np.all(np.diff(particles.tip_phi0.values) > 0)


@pytest.mark.parametrize("eps4", ["0", "0.05"])
def test_the_crystal_keeps_the_octants_axis_permutations(tmp_path, eps4):
    """On the cubic lattice the octant, the seed, the lattice and its mirror ghosts are
    unchanged by x <-> y <-> z, and so is the cubic anisotropy (KR1c) with its flux's ghost
    signs: the tips along the three axes at t = 10 are equal to round-off (measured: 11.0211
    W0 within 5e-15 at eps4 = 0, 11.9553 within 7e-15 at 0.05), the x axis's the recorded."""
    ds = result(tmp_path, "iso", *PARTICLES, f"model.eps4={eps4}")
    x, phi = np.column_stack([ds.x, ds.y, ds.z]), ds.psi.values[-1]
    tips = []
    for axis in range(3):
        others = [k for k in range(3) if k != axis]
        on_axis = np.flatnonzero(np.abs(x[:, others]).max(axis=1) < 1e-9)
        order = on_axis[np.argsort(x[on_axis, axis])]
        tips.append(last_crossing(x[order, axis], phi[order], 0.0))
    assert tips[0] == pytest.approx(float(ds.tip_phi0[-1]), abs=1e-12)
    assert tips[0] > 10.0  # it grew
    assert max(tips) - min(tips) < 1e-12


def test_the_flux_changes_sign_across_each_wall_it_crosses():
    bbox = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    ghosts = np.array([[-0.1, 0.5, 0.5], [0.5, 1.1, 0.5], [-0.1, -0.1, 1.2], [0.5, 0.5, 0.5]])
    np.testing.assert_array_equal(flux_signs(ghosts, bbox),
                                  [[-1, 1, 1], [1, -1, 1], [-1, -1, -1], [1, 1, 1]])


@pytest.mark.parametrize("overrides, message", [
    (["particles=random"], r"particles = 'random' is not allowed: lattice"),
    (["solver.heat_substeps=2"], r"solver.heat_substeps = 2 is not allowed: 1 on 3D"),
    (["solver.weights=float32"], r"solver.weights = 'float32' is not allowed"),
    (["narrow_band=dendrite", "narrow_band.stencil=hexagonal"],
     r"narrow_band.stencil = 'hexagonal' is not allowed: plain or isotropic"),
])
def test_what_3d_particles_do_not_take_is_refused_in_one_line(overrides, message):
    with pytest.raises(ConfigError, match=message) as refusal:
        validate(composed(*CASE, *PARTICLES, *overrides, base=()))
    assert "\n" not in str(refusal.value)


@pytest.mark.parametrize("stencil, bound", [("auto", "0.07294"), ("plain", "0.07165")])
def test_a_dt_over_the_operators_bound_is_refused_naming_it(tmp_path, stencil, bound):
    """The particles' limits come from the folded Laplacian's spectrum
    (:func:`sphpf.solvers.sph_pfm3d.step_bounds3d`): at 0.8 W0 the heat limit is 0.07294
    with the default stencil (isotropic_lap4, its Laplacian fourth order) and 0.07165 with
    MLS-S4's own weights (the 19-point grid's 0.1077); dt = 0.08 is refused with the bound
    in the message."""
    with pytest.raises(ConfigError, match=r"dt = 0.08 is not allowed: above the stability "
                                          rf"bound dt < {bound}"):
        run(composed(*CASE, *PARTICLES, "dt=0.08", f"solver.stencil={stencil}", base=()),
            tmp_path)
