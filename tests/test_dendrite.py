"""Scenes seed, multi_seed, planar: the result contract, both solvers, the guards."""

import numpy as np
import pytest
from conftest import composed

from sphpf import ConfigError
from sphpf.io import load
from sphpf.runner import run

SMALL = ["geometry.length=1.2", "particles.spacing=0.04", "kernel=mls_s4", "t_end=0.02",
         "output.every=20"]



def test_seed_result_contract(tmp_path):
    ds = load(run(composed("scene=seed", *SMALL), tmp_path))
    assert ds.attrs["status"] == "completed"
    for name in ("solid_fraction", "tip_distance", "tip_velocity", "wall_gap"):
        assert ds[name].dims == ("time",) and "long_name" in ds[name].attrs
    assert ds.tip_distance_arm.dims == ("time", "arm") and ds.sizes["arm"] == 4
    assert ds.psi.dims == ("snapshot", "node") and ds.x.dims == ("node",)
    # it grows: the tip moves out from the seed radius and the solid fraction rises
    assert ds.tip_distance[-1] > 2 * ds.tip_distance[0]
    assert np.all(np.diff(ds.solid_fraction.values) > 0)
    assert ds.psi_min.min() > -0.1 and ds.psi_max.max() < 1.1
    # theta0 = 0, a lattice and a seed at the centre of a square: the discretization is
    # symmetric under the square's eight symmetries, so the four arms agree to round-off
    # (measured 1.4e-15 relative at t = 0.02); 1e-12 leaves room for summation order, and
    # a lattice 1e-6 longer along y than along x (3.5e-6 between the arms) fails it
    arms = ds.tip_distance_arm.values[-1]
    assert np.ptp(arms) < 1e-12 * arms.mean()
    assert (tmp_path / "psi_T_final.png").exists()


def test_fd_solver_runs_the_same_scene(tmp_path):
    # at the paper's spacing 0.02 (at 0.04 the interface is under-resolved and the two
    # discretizations differ by 25 %)
    fine = [*SMALL, "particles.spacing=0.02"]
    particles = load(run(composed("scene=seed", *fine), tmp_path / "p"))
    grid = load(run(composed("scene=seed", "solver=fd", *fine), tmp_path / "g"))
    assert grid.attrs["solver"] == "fd" and grid.attrs["status"] == "completed"
    # same model, same spacing: the two discretizations agree on the growth to 5 %
    assert float(grid.solid_fraction[-1]) == pytest.approx(float(particles.solid_fraction[-1]),
                                                           rel=0.05)
    assert float(grid.tip_distance[-1]) == pytest.approx(float(particles.tip_distance[-1]),
                                                         rel=0.05)


@pytest.mark.parametrize("scene", ["multi_seed", "planar"])
def test_other_scenes_grow(scene, tmp_path):
    extra = ["scene.count=2", "scene.min_gap=0.4"] if scene == "multi_seed" else []
    ds = load(run(composed(f"scene={scene}", *SMALL, *extra), tmp_path))
    assert ds.attrs["status"] == "completed"
    assert ds.solid_fraction[-1] > ds.solid_fraction[0]
    assert ds.psi_min.min() > -0.1 and ds.psi_max.max() < 1.1


def psi_half_crossing(y, psi):
    """The highest y where psi falls through 0.5 (linear interpolation), y increasing."""
    order = np.argsort(y)
    y, psi = y[order], psi[order]
    k = int(np.flatnonzero((psi[:-1] >= 0.5) & (psi[1:] < 0.5))[-1])
    return float(y[k] + (psi[k] - 0.5) / (psi[k] - psi[k + 1]) * (y[k + 1] - y[k]))


def flat_front_reference(length, height, width, t_end, nodes=241):
    """Kobayashi's model for a flat front, psi(y, t) and T(y, t) on [0, length], by explicit
    finite differences on its own fine grid (written out here, not the library's): with
    psi_x = 0 the growth angle is +-pi/2 (0 where grad psi vanishes), so Eq. 26's eps is
    eps_bar (1 + delta) for mode 4 and theta0 = 0, eps' = 0 and Eq. 29 is
    ``tau psi_t = eps^2 psi_yy + psi (1 - psi) (psi - 1/2 + m(T))``, with
    ``T_t = T_yy + K psi_t``; zero flux at both ends (mirror nodes). The psi = 0.5 crossing
    at t_end."""
    from sphpf.models.kobayashi import KobayashiParams

    p = KobayashiParams()
    assert (p.mode, p.theta0, p.conductivity_liquid, p.conductivity_solid) == (4, 0, 1, 1)
    y = np.linspace(0.0, length, nodes)
    dy = y[1] - y[0]
    eps2 = (p.eps_bar * (1.0 + p.delta)) ** 2
    psi = 0.5 * (1.0 - np.tanh((y - height) / width))
    T = np.full(nodes, 1.0 - p.undercooling)
    steps = int(np.ceil(t_end / (0.4 * dy * dy / max(1.0, eps2 / p.tau))))
    dt = t_end / steps

    def laplacian(f):
        out = np.empty_like(f)
        out[1:-1] = f[2:] - 2.0 * f[1:-1] + f[:-2]
        out[0], out[-1] = 2.0 * (f[1] - f[0]), 2.0 * (f[-2] - f[-1])
        return out / (dy * dy)

    for _ in range(steps):
        m = p.alpha / np.pi * np.arctan(p.gamma0 * (1.0 - T))
        dpsi = dt / p.tau * (eps2 * laplacian(psi) + psi * (1.0 - psi) * (psi - 0.5 + m))
        T = T + dt * laplacian(T) + p.latent_heat * dpsi
        psi = psi + dpsi
    return psi_half_crossing(y, psi)


def test_a_flat_front_moves_as_the_1d_model_says(tmp_path):
    """scene=planar with no perturbation (a flat front at 0.3 in a box of 0.6, psi a tanh
    of width 0.01) against :func:`flat_front_reference` at the run's final time: measured
    front 0.51157 against 0.51150 after moving 0.21 (particles 0.02, MLS-S4; the reference
    on 241 nodes is within 1e-5 of 481). The bound, 0.5 % of the distance moved (~15x the
    difference), fails a front velocity off by a percent or two (a latent heat 5 % high
    moves it back by 3.2 % of the distance)."""
    length, height, width = 0.6, 0.3, 0.01
    ds = load(run(composed("scene=planar", f"geometry.length={length}",
                           "particles.spacing=0.02", "kernel=mls_s4", "scene.amplitude=0",
                           f"scene.width={width}", "t_end=0.03", "output.every=500",
                           "output.plot=false"), tmp_path))
    assert ds.attrs["status"] == "completed"
    x, y, psi = ds.x.values, ds.y.values, ds.psi.values[-1]
    column = np.abs(x - length / 2) < 1e-9
    position = psi_half_crossing(y[column], psi[column])
    expected = flat_front_reference(length, height, width, float(ds.t[-1]))
    moved = expected - height
    assert moved > 0.15  # it grew by more than seven spacings
    assert abs(position - expected) < 0.005 * moved, (position, expected)


def test_seed_outside_the_domain_names_the_key(tmp_path):
    with pytest.raises(ConfigError, match=r"scene.centre"):
        run(composed("scene=seed", *SMALL, "scene.centre=[5.0,5.0]"), tmp_path)


def test_dt_above_the_bound_is_refused(tmp_path):
    with pytest.raises(ConfigError, match="above the stability bound"):
        run(composed("scene=seed", *SMALL, "dt=0.01"), tmp_path)


def test_blow_up_stops_the_run_and_keeps_the_last_good_state(tmp_path, monkeypatch):
    from sphpf import NumericalError
    from sphpf.solvers import sph_pfm

    checks = {"n": 0}

    def bad_on_third_record(self):
        checks["n"] += 1
        return 7 if checks["n"] == 3 else -1

    monkeypatch.setattr(sph_pfm.Stepper, "first_bad_particle", bad_on_third_record)
    with pytest.raises(NumericalError, match=r"blow-up at step \d+ .* particle 7, x = "):
        run(composed("scene=seed", *SMALL), tmp_path)
    ds = load(tmp_path / "result.nc")
    assert ds.attrs["status"].startswith("blow-up")
    assert ds.sizes["time"] == 2  # the records before the bad one
    assert int(ds.attrs["steps"]) == int(ds.step[-1])  # the saved state is the last good one


def _interrupt_on_call(count):
    calls = {"n": 0}

    def interrupt(original):
        def step(*args, **kwargs):
            calls["n"] += 1
            if calls["n"] == count:
                raise KeyboardInterrupt
            return original(*args, **kwargs)
        return step
    return interrupt


@pytest.mark.parametrize("solver", ["sph_pfm", "fd"])
def test_ctrl_c_keeps_the_records_so_far_and_exits_130(solver, tmp_path, monkeypatch):
    from sphpf import RunInterrupted
    from sphpf.run import exit_code
    from sphpf.solvers import fd, sph_pfm

    interrupt = _interrupt_on_call(50)
    if solver == "fd":
        monkeypatch.setattr(fd, "step", interrupt(fd.step))
    else:
        monkeypatch.setattr(sph_pfm.Stepper, "step", interrupt(sph_pfm.Stepper.step))
    with pytest.raises(RunInterrupted, match=r"interrupted at step 49 ") as caught:
        run(composed("scene=seed", *SMALL, f"solver={solver}"), tmp_path)
    assert exit_code(caught.value) == 130
    ds = load(tmp_path / "result.nc")
    assert ds.attrs["status"].startswith("interrupted")
    # records every 20 steps: steps 0, 20 and 40 were recorded before the interrupt
    np.testing.assert_array_equal(ds.step.values, [0, 20, 40])
    assert np.isfinite(ds.psi.values).all()


# A six-fold crystal at theta0 = 0 in a box of 1.8 to t = 0.05: its arms reach 0.63 from the
# centre, clear of the walls at 0.9 (default suite; every family is the slow test below).
MODE_6 = ["scene=seed", "geometry.length=1.8", "kernel=mls_s4", "model.mode=6", "t_end=0.05",
          "output.every=500", "output.plot=false"]


def assert_six_arms(ds, tolerance):
    """Six arms: the x axis and y axis are mirror lines of the lattice and of the crystal
    (cos 6 theta): the two arms along x agree, and the four at +-60 and +-120 degrees, to
    ``tolerance``; the square lattice slows the arms along x against the others by its own
    anisotropy only (a few tenths of a percent)."""
    assert ds.attrs["status"] == "completed"
    assert int(ds.attrs["arm_count"]) == 6 and ds.sizes["arm"] == 6
    arms = ds.tip_distance_arm.values[-1]  # at 0, 60, 120, 180, 240, 300 degrees
    along_x, oblique = arms[[0, 3]], arms[[1, 2, 4, 5]]
    assert np.ptp(along_x) < tolerance * along_x.mean()
    assert np.ptp(oblique) < tolerance * oblique.mean()
    assert abs(along_x.mean() / oblique.mean() - 1) < 0.01
    assert 0.5 < arms.max() < 0.8  # grown from the seed, clear of the walls


def test_a_mode_6_dendrite_grows_six_arms_on_the_particles(tmp_path):
    """Measured: arms 0.6269 (along x) and 0.6304, -0.57 %; the mirror pairs agree to
    round-off (MLS on a lattice: 1e-12 leaves room for summation order)."""
    ds = load(run(composed(*MODE_6, "particles.spacing=0.04"), tmp_path))
    assert_six_arms(ds, 1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("family", ["sph_wendland", "rbf_ge", "rbf_imq", "mls_s3", "mls_s4",
                                    "sph_cubic", "sph_gauss"])
@pytest.mark.parametrize("mode", [4, 6])
def test_arm_count_matches_the_anisotropy_mode(family, mode, tmp_path):
    """One job of experiments/kernels.yaml (every family, modes 4 and 6): the 0.5-isocontour
    has `mode` arms."""
    ds = load(run(composed("scene=seed", "geometry.length=3.6", "particles.spacing=0.02",
                           f"kernel={family}", f"model.mode={mode}", "t_end=0.12",
                           "output.every=500", "output.plot=false"), tmp_path))
    assert ds.attrs["status"] == "completed"
    assert int(ds.attrs["arm_count"]) == mode
