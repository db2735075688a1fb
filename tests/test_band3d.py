"""The narrow band in 3D (:mod:`sphpf.steppers.band3d`, ``scene=kr_steady_tip geometry=octant
solver=sph_pfm particles=lattice narrow_band=fine_heat``): against the all-particle run of
test_kr_particles_3d's reduced case and on the anisotropy benchmark's equilibrium crystal,
the latent heat's balance through the transposed trilinear rows, the octant's axis
permutations, the shared 3D stencil, the mirror index maps, checkpoint and resume, and the
one-line refusals."""

import math

import numpy as np
import pytest
from conftest import composed

from sphpf import ConfigError
from sphpf import crystal_shape as cs
from sphpf.diagnostics import last_crossing
from sphpf.discretization import band3d
from sphpf.discretization.band_stencil3d import lattice_stencil3d, stencil_report3d
from sphpf.geometry.solids import octant
from sphpf.io import load
from sphpf.models.karma_rappel import KarmaRappelParams
from sphpf.runner import run, validate
from sphpf.scenes.kr_steady_tip3d import problem
from sphpf.solvers.band_kernels import deposit_latent
from sphpf.steppers import build, method_of

# test_kr_particles_3d's case: a corner seed of 5 W0 in a 16 W0 octant (karma_rappel_1998)
# to t = 10 tau0
CASE = ["scene=kr_steady_tip", "geometry=octant", "geometry.length=16", "scene.radius=5",
        "t_end=10", "scene.record_interval=1", "scene.velocity_window=4",
        "output.plot=false", "solver=sph_pfm", "particles=lattice", "kernel=mls_s4"]
BAND = ["narrow_band=fine_heat", "narrow_band.spacing=0.8", "particles.spacing=1.6"]
PARTICLES = ["narrow_band=off", "particles.spacing=0.8"]


def tip_and_velocity(ds):
    """The tip (phi = 0 on the x axis) at t = 10 and V = (tip(10) - tip(6)) / 4, linear
    between records."""
    start, end = np.interp([6.0, 10.0], ds.t.values, ds.tip_phi0.values)
    return end, (end - start) / 4.0


def stepper_of(*overrides, t_end: float = 10.0):
    """The band stepper of the case, stepped to ``t_end``."""
    config = composed(*CASE, *BAND, *overrides, base=())
    stepper = build(config, problem(config), True)
    while stepper.t < t_end - 1e-9:
        stepper.advance()
    return stepper


@pytest.mark.parametrize("band_stencil, particle_stencil", [("plain", "plain"),
                                                             ("isotropic_lap4", "auto")])
def test_the_band_follows_the_all_particle_run(tmp_path, band_stencil, particle_stencil):
    """Band nodes at 0.8 W0 (phi and U) over domain particles at 1.6 W0 (U) against every
    particle at 0.8 W0, with the same stencil (MLS-S4's own weights, or the particles'
    default moment-corrected one). Measured (t = 10 tau0): plain, tip 11.94588 against
    11.94535 (+0.005 %), V 0.53792 against 0.53815 (-0.04 %), solid volume 736.37 against
    736.03; isotropic_lap4, tip 11.87712 against 11.87422 (+0.02 %), V 0.53222 against
    0.52872 (+0.66 %), volume 730.74 against 730.23. Without U on the band
    (``narrow_band=on``: U at the nodes from the coarse particles) the plain tip is 12.203
    (+2.2 %): the coarse particles alone are too coarse for the latent heat's field."""
    banded = load(run(composed(*CASE, *BAND, f"narrow_band.stencil={band_stencil}", base=()),
                      tmp_path / "band"))
    full = load(run(composed(*CASE, *PARTICLES, f"solver.stencil={particle_stencil}",
                             base=()), tmp_path / "particles"))
    assert banded.attrs["status"] == "completed" and banded.attrs["narrow_band"] == "on"
    assert banded.attrs["particles"] == 11**3 and banded.attrs["fine_heat"] == "on"
    (tip_b, v_b), (tip_f, v_f) = tip_and_velocity(banded), tip_and_velocity(full)
    assert tip_b == pytest.approx(tip_f, rel=0.005)
    assert v_b == pytest.approx(v_f, rel=0.01)
    volume_b, volume_f = (np.interp(10.0, ds.t.values, ds.solid_area.values)
                          for ds in (banded, full))
    assert volume_b == pytest.approx(volume_f, rel=0.01)
    assert banded.band_rebuilds.values[-1] >= 1  # the band followed the tip
    assert np.all(banded.band_margin.values > 0)
    assert np.all(np.diff(banded.tip_phi0.values) > 0)
    assert np.all(np.isfinite(banded.tip_radius.values))


def test_the_latent_heat_returns_to_the_particles_conservatively():
    """The band's phi change deposited through the transposed trilinear rows:
    ``sum_d V_d dU_d = 1/2 sum_b V_b dphi_b`` to round-off (the step's own dphi, into U = 0);
    each row is positive and sums to 1."""
    stepper = stepper_of(t_end=3.0)
    solver = stepper.solver
    assert np.abs(solver.dpsi).max() > 1e-3  # the interface moved in the last step
    U = np.zeros(solver.T.shape)
    released = deposit_latent(solver.dpsi, solver.active, solver.row_of, solver.row_index,
                              solver.row_weight, 0.5, solver.band_volume,
                              solver.inverse_volume, U, np.zeros_like(solver._deposit))
    expected = 0.5 * float(solver.band_volume[solver.active] @ solver.dpsi)
    gained = float(stepper.volume @ U[:stepper.n])
    assert released == pytest.approx(expected, rel=1e-13)
    assert abs(gained - expected) < 1e-13 * np.abs(0.5 * solver.band_volume[solver.active]
                                                    * solver.dpsi).sum()
    rows = stepper.rows.weight[solver.row_of[solver.active]]
    assert rows.min() >= 0.0
    np.testing.assert_allclose(rows.sum(axis=1), 1.0, rtol=0, atol=1e-15)


@pytest.mark.parametrize("eps4", ["0", "0.05"])
def test_the_band_keeps_the_octants_axis_permutations(eps4):
    """The octant, the seed, the lattices, the shared stencil and the mirror maps are
    unchanged by x <-> y <-> z, and so is (KR1c) with the flux odd across the walls: the
    tips along the three axes of the key grid at t = 10 are equal to round-off."""
    stepper = stepper_of(f"model.eps4={eps4}")
    lattice, phi = stepper.lattice, stepper.solver.psi
    pad, line = lattice.pad, lattice.pad + np.arange(lattice.cells[0] + 1)
    x = lattice.spacing * (line - pad)
    tips = [last_crossing(x, phi[lattice.flat(*keys)], 0.0)
            for keys in ((line, pad, pad), (pad, line, pad), (pad, pad, line))]
    assert tips[0] > 10.0  # it grew
    assert max(tips) - min(tips) < 1e-12


def test_the_3d_stencil_is_exact_on_quadratics_and_shared_by_the_axes():
    """The plain MLS-S4 stencil over the sphere of 2.5 spacings: gradient and Laplacian
    exact on every polynomial of degree <= 2, the same weights under axis permutations, a
    stable unit Laplacian (its symbol's bound below Gershgorin's)."""
    config = composed(*CASE, *BAND, base=())
    stencil = lattice_stencil3d(config.kernel, 0.8, 25, 25)
    assert len(stencil.offsets) == 81  # |o| <= 2.5: 1 + 6 + 12 + 8 + 6 + 24 + 24
    x = 0.8 * stencil.ijk.astype(float)
    for a in range(3):
        for b in range(3):
            f = x[:, a] * x[:, b]
            assert abs(stencil.laplacian @ f - (2.0 if a == b else 0.0)) < 1e-10
            for axis, dN in enumerate((stencil.dNdx, stencil.dNdy, stencil.dNdz)):
                assert abs(dN @ f) < 1e-10  # zero gradient at the origin
                assert abs(dN @ x[:, a] - (1.0 if axis == a else 0.0)) < 1e-10
    swapped = {tuple(o): w for o, w in zip(stencil.ijk[:, [1, 2, 0]], stencil.laplacian,
                                           strict=True)}
    for o, w in zip(stencil.ijk, stencil.laplacian, strict=True):
        assert swapped[tuple(o)] == pytest.approx(w, rel=1e-12, abs=1e-14)
    report = stencil_report3d(stencil)
    assert not report.growing and 0 < report.dt_max < math.inf
    with pytest.raises(ValueError, match="3D band stencil kind 'hexagonal'"):
        lattice_stencil3d(config.kernel, 0.8, 25, 25, "hexagonal")


@pytest.mark.parametrize("width", [None, 3.0])
def test_the_octants_wall_ghosts_are_mirror_nodes_with_odd_normal_flux(width):
    """On the cube and on an octant 4 long and 3 across (``geometry.width``): each ghost is
    its mirror node across the nearest wall, past each wall's own position."""
    lattice = band3d.make_lattice3(octant(4.0, width), 1.0, 2.5)
    cells = np.array([4, 4, 4] if width is None else [4, 3, 3])
    assert lattice.pad == 3 and lattice.shape == tuple(int(c) + 7 for c in cells[::-1])
    keys = lattice.indices(lattice.ghost_ids) - lattice.pad
    source = lattice.indices(lattice.ghost_source) - lattice.pad
    expected = np.where(keys < 0, -keys, np.where(keys > cells, 2 * cells - keys, keys))
    np.testing.assert_array_equal(source, expected)
    np.testing.assert_array_equal(lattice.ghost_signs, np.where(keys == expected, 1.0, -1.0))
    assert lattice.inside[lattice.ghost_source].all()
    assert lattice.volume.sum() == pytest.approx(np.prod(cells), rel=1e-14)  # walls: half


def test_the_tricubic_ring_rows_are_exact_on_tensor_cubics():
    """``narrow_band.fine_heat_ring=tricubic``: each ring row (4 particles per axis, mirror
    particles past a wall) sums to 1 and reproduces every tensor-product cubic
    ``x^a y^b z^c`` (a, b, c <= 3) at the nodes whose 4^3 donors lie inside the box; the
    trilinear rows reproduce degree 1 only (the error of x^2 at such a node is
    ``f (1 - f) S^2``, S = 3.2)."""
    stepper = stepper_of("particles.spacing=3.2", "narrow_band.fine_heat_ring=tricubic",
                         t_end=0.0)
    lattice, solver, m = stepper.lattice, stepper.solver, stepper.m
    ring = solver.ring
    row_of, index, weight = solver._ring_rows
    rows = weight[row_of[ring]]
    np.testing.assert_allclose(rows.sum(axis=1), 1.0, rtol=0, atol=1e-14)
    keys = lattice.indices(ring) - lattice.pad
    count = lattice.cells // m  # the last particle's key along each axis
    cell = np.minimum(keys // m, count - 1)
    interior = ((cell >= 1) & (cell + 2 <= count)).all(axis=1)
    assert interior.sum() > 100
    x_node = lattice.points(ring[interior])
    x_particle = stepper.x
    for a, b, c in [(0, 0, 0), (1, 2, 3), (3, 3, 3), (2, 0, 1), (3, 1, 0)]:
        f = x_particle[:, 0]**a * x_particle[:, 1]**b * x_particle[:, 2]**c
        got = (weight[row_of[ring[interior]]] * f[index[row_of[ring[interior]]]]).sum(axis=1)
        exact = x_node[:, 0]**a * x_node[:, 1]**b * x_node[:, 2]**c
        np.testing.assert_allclose(got, exact, rtol=1e-11, atol=1e-9 * np.abs(exact).max())
    linear = stepper.rows
    f = x_particle[:, 0]**2
    lin = (linear.weight[linear.row_of[ring[interior]]] *
           f[linear.index[linear.row_of[ring[interior]]]]).sum(axis=1)
    assert np.abs(lin - x_node[:, 0]**2).max() == pytest.approx(0.25 * 3.2**2, rel=1e-9)


def test_a_tricubic_ring_brings_the_coarse_heat_band_to_the_all_particle_run(tmp_path):
    """Heat particles at 3.2 W0 (four band spacings) under the band at 0.8 W0, against
    every particle at 0.8 W0 (the default isotropic_lap4 stencil on both): U to the band's
    ring by tricubic rows instead of trilinear ones takes the tip's error at t = 10 from
    -0.27 % to -0.07 % and V's from -0.85 % to -0.03 % (measured: trilinear 11.84221,
    0.52424; tricubic 11.86593, 0.52855; particles 11.87422, 0.52872). Feeding the band's
    U back into the particles it covers (``fine_heat_feedback=inject``) does not: 11.84003,
    0.52366 (docs: The narrow band, "In 3D")."""
    coarse = [*BAND, "particles.spacing=3.2", "narrow_band.stencil=isotropic_lap4"]
    full = tip_and_velocity(load(run(composed(*CASE, *PARTICLES, "solver.stencil=auto",
                                              base=()), tmp_path / "particles")))
    errors = {}
    for ring in ("trilinear", "tricubic"):
        ds = load(run(composed(*CASE, *coarse, f"narrow_band.fine_heat_ring={ring}",
                               base=()), tmp_path / ring))
        assert ds.attrs["fine_heat_ring"] == ring
        errors[ring] = np.abs(np.subtract(tip_and_velocity(ds), full))
    assert (errors["tricubic"] < 0.5 * errors["trilinear"]).all()
    assert errors["tricubic"][0] < 0.002 * full[0]


def test_the_fed_particles_take_the_bands_u_and_the_balance_books_it():
    """``narrow_band.fine_heat_feedback``: after a step each fed particle (a particle
    spacing or more inside the active set, none a donor of the ring) holds its node's U on
    the band (inject) or its trilinear hat's volume mean (average), and the particles' heat
    is the latent heat released plus what the feedback injected, to round-off."""
    for mode in ("inject", "average"):
        stepper = stepper_of(f"narrow_band.fine_heat_feedback={mode}", t_end=3.0)
        solver = stepper.solver
        fed = solver.feedback_particles
        assert len(fed) > 10
        fine = (solver.U_fine[solver.feedback_nodes] * solver.feedback_weights).sum(axis=1)
        np.testing.assert_allclose(solver.T[fed], fine, rtol=0, atol=1e-15)
        if mode == "inject":
            np.testing.assert_array_equal(solver.feedback_nodes[:, 0],
                                          stepper.particle_nodes[fed])
        ring_rows = stepper.rows.row_of[solver.ring]
        donors = np.unique(stepper.rows.index[ring_rows][stepper.rows.weight[ring_rows] > 0])
        assert not np.isin(fed, donors).any()
        balance = stepper.heat_gained() - solver.latent_released - solver.feedback_heat
        assert abs(balance) < 1e-12 * solver.latent_released


def test_a_stopped_band_run_resumes_bit_for_bit(tmp_path, monkeypatch):
    """Stopped at step 23 (before the band's rebuild near step 40) and resumed, the band's
    records and final fields equal the uninterrupted run's."""
    from test_integrators import assert_stop_resumes

    assert_stop_resumes(tmp_path, monkeypatch, "band3d",
                        [*CASE, *BAND, "output.checkpoint_every=5"],
                        ["tip_phi0", "solid_area", "band_rebuilds", "latent_released",
                         "heat_gained", "psi", "T"])


def test_the_band_is_the_method_of_a_3d_band_run():
    config = composed(*CASE, *BAND, base=())
    assert method_of(config, True) == "band3d"
    assert method_of(config, False) == "particles"


@pytest.mark.parametrize("overrides, message", [
    (["narrow_band.stencil=hexagonal"], r"narrow_band.stencil = 'hexagonal' is not allowed: "
                                        r"plain or isotropic"),
    (["narrow_band.refinement=gauss"], r"particles = 'lattice' is not allowed: mesh \(its "
                                        r"cells hold the Gauss points\)"),
    (["particles=random"], r"particles = 'random' is not allowed: lattice"),
    (["solver.integrator=ssprk2"], r"solver.integrator = 'ssprk2' is not allowed: euler"),
    (["dt=0.05"], r"dt = 0.05 is not allowed: auto or null"),
    (["narrow_band.fine_heat_rkl2=true"], r"narrow_band.fine_heat_rkl2 = True is not allowed"),
    (["narrow_band.spacing=0.7"], r"narrow_band.spacing = 0.7 is not allowed: a whole "
                                  r"fraction of geometry.length"),
    (["particles.spacing=2"], r"particles.spacing = 2(.0)? is not allowed: a whole multiple"),
    (["model=kobayashi"], r"model = 'kobayashi' is not allowed: karma_rappel"),
    (["narrow_band.half_width=0.6"], r"narrow_band.half_width = 0.6 is not allowed: the band "
                                     r"is too narrow"),
    (["narrow_band.fine_heat_feedback=yes"], r"narrow_band.fine_heat_feedback = 'yes' is not "
                                             r"allowed: none or inject or average"),
    (["narrow_band=on", "narrow_band.fine_heat_feedback=inject"],
     r"narrow_band.fine_heat_feedback = 'inject' is not allowed: none without "
     r"narrow_band.fine_heat"),
    (["narrow_band.fine_heat_ring=cubic"], r"narrow_band.fine_heat_ring = 'cubic' is not "
                                           r"allowed: trilinear or tricubic"),
    (["geometry.width=12.4"], r"narrow_band.spacing = 0.8 is not allowed: a whole fraction "
                              r"of geometry.width = 12.4"),
    (["geometry.width=8"], r"scene.radius = 5(.0)? is not allowed: in \(0, half the octant's "
                           r"shortest edge = 4\)"),
    (["geometry.width=-1"], r"geometry.width must be a positive number, got -1"),
])
def test_what_the_3d_band_does_not_take_is_refused_in_one_line(overrides, message):
    with pytest.raises(ConfigError, match=message) as refusal:
        validate(composed(*CASE, *BAND, *overrides, base=()))
    assert "\n" not in str(refusal.value)


def equilibrium_fit(method_keys: list[str], eps4: float, R0: float = 4.0,
                    length: float = 9.6, t_end: float = 20.0) -> dict:
    """benchmarks/particles3d_anisotropy.py's crystal at a fifth of its size: a sphere of R0
    at the octant's corner, U0 = -2 d0 / R0 (its equilibrium), D = 1, to ``t_end``; the
    effective eps4 (:func:`sphpf.crystal_shape.effective_eps4`) of phi on the 0.8 W0 nodes
    (the band's key grid or the particles), mirrored across the octant's three planes."""
    U0 = -2.0 * KarmaRappelParams(eps4=eps4, diffusivity=1.0).capillary_length / R0
    config = composed("scene=kr_steady_tip", "geometry=octant", f"geometry.length={length:g}",
                      f"scene.radius={R0:g}", "solver=sph_pfm", "particles=lattice",
                      "kernel=mls_s4", f"model.eps4={eps4:g}", "model.diffusivity=1",
                      f"model.undercooling={U0!r}", *method_keys, base=())
    band = config.narrow_band.enabled
    stepper = build(config, problem(config), band)
    while stepper.t < t_end - 1e-9:
        stepper.advance()
    if band:
        lattice, pad = stepper.lattice, stepper.lattice.pad
        cx, cy, cz = lattice.cells
        nodes = stepper.solver.psi.reshape(lattice.shape)[pad:pad + cz + 1,
                                                         pad:pad + cy + 1, pad:pad + cx + 1]
    else:
        keys = np.rint(stepper.x / 0.8).astype(int)
        nodes = np.empty(keys.max(axis=0)[::-1] + 1)
        nodes[keys[:, 2], keys[:, 1], keys[:, 0]] = stepper.solver.psi[:stepper.n]
    n = np.array(nodes.shape)
    whole = np.pad(nodes, [(m - 1, 0) for m in n], mode="reflect")  # each plane once
    return cs.effective_eps4(whole, -(n[::-1] - 0.5) * 0.8, 0.8)


def test_the_bands_effective_anisotropy_is_the_all_particle_runs():
    """The band (phi at 0.8 W0, U at 1.6 W0 and on the band, the particles' default
    stencil isotropic_lap4 on the band) reads the effective eps4 of every particle at 0.8
    W0 stepped: the phi operators are the same lattice rows and U is near uniform, so what
    the two differ by is the band's own code (its kernels, index sets, mirror maps, coarse
    heat). Measured (R0 = 4, t = 20): band 0.01678927, particles 0.01678926 (1.4e-8 apart),
    both -1.8 % of the input (the small crystal's; at R0 = 16, t = 400 both 0.017093,
    benchmarks/results/band3d_anisotropy_*); the band's ``isotropic`` stencil instead:
    0.016412 (3.8e-4 lower), U from the coarse particles alone (``narrow_band=on``):
    1.5e-7 higher."""
    band = equilibrium_fit([*BAND, "narrow_band.stencil=isotropic_lap4"], 0.0171)
    full = equilibrium_fit([*PARTICLES, "solver.stencil=isotropic_lap4"], 0.0171)
    assert abs(band["eps4"] - full["eps4"]) < 1e-6
    assert band["eps4"] == pytest.approx(0.0171, rel=0.05)




def test_the_sextic_band_stencil_cuts_the_small_crystals_spurious_anisotropy():
    """At input eps4 = 0 the crystal's anisotropy is the lattice's alone (W = W0, A = 0:
    only the Laplacian weights act on phi), zero in the continuum. On the crystal of R0 = 4
    (t = 20): isotropic_lap4 -2.78e-4, isotropic_lap4_sextic (its sixth moments
    direction-free, tests/test_band_stencil3d.py) -9.4e-5; at R0 = 16 in the benchmark
    -1.65e-4 and -2.1e-5 (benchmarks/results/band3d_anisotropy_*)."""
    fit = equilibrium_fit([*BAND, "narrow_band.stencil=isotropic_lap4_sextic"], 0.0)
    assert abs(fit["eps4"]) < 1.3e-4
