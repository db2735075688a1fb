"""Scene ``heat``: zero-flux walls by ghost particles on every geometry, proved on the heat
equation (exact decaying modes, relaxation on domains with cavities, clear errors)."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import composed

from sphpf import ConfigError, NumericalError
from sphpf.io import load
from sphpf.runner import run, validate
from sphpf.scenes import heat

MODE = {"square": "mode_square", "disk": "mode_disk"}



def heat_run(*overrides):
    config = validate(composed("scene=heat", *overrides))
    return heat.run(config)


@pytest.mark.parametrize("distribution", ["lattice", "mesh"])
@pytest.mark.parametrize("geometry", ["square", "disk"])
@pytest.mark.parametrize("family,laplacian,conservative,h", [
    # the corrected weights (default) at the families' default support, near-flat RBF-GE too
    ("mls_s4", "corrected", False, 2.5), ("rbf_ge", "corrected", False, 2.5),
    ("rbf_imq", "corrected", True, 2.5), ("rbf_phs", "corrected", False, 3.0),
    # Brookshaw's Laplacian as printed needs 3 spacings of support: at 2.5 it is off by up
    # to 0.5 lambda on the irregular stencils next to a curved wall (-6 % on the disk lattice)
    ("mls_s4", "brookshaw", False, 3.0), ("mls_s3", "brookshaw", False, 3.0),
])
def test_exact_mode_decays_at_the_exact_rate(geometry, distribution, family, laplacian,
                                             conservative, h):
    ds = heat_run(f"geometry={geometry}", f"scene.initial={MODE[geometry]}",
                  f"particles={distribution}", f"kernel={family}", f"kernel.h={h}",
                  f"kernel.laplacian={laplacian}", f"scene.conservative={conservative}",
                  "gamma=0.01")
    # default t_end: the exact amplitude has decayed to 1/e
    assert ds.amplitude_exact[-1] / ds.amplitude_exact[0] == pytest.approx(np.exp(-1.0))
    assert abs(float(ds.amplitude_error)) < 0.02
    assert float(ds.max_real_eigenvalue) <= 1e-9 * float(ds.spectral_radius)


def test_result_file_holds_the_fields_and_the_particles(tmp_path):
    path = run(composed("scene=heat", "geometry=square_with_hole", "kernel=mls_s4",
                        "scene.initial=random", "particles.spacing=0.25", "scene.snapshots=3",
                        "+plot=particles"), tmp_path)
    ds = load(path)
    assert ds.T.dims == ("snapshot", "node") and ds.sizes["snapshot"] == 3
    for name in ("t_snapshot", "x", "y", "kind", "volume", "mean", "max", "min", "dt_bound"):
        assert name in ds.variables and "long_name" in ds[name].attrs
    ghost = ds.kind.values == 2
    assert ghost.any() and (ds.kind.values[~ghost] == 0).all()
    assert ds.volume.values[~ghost].sum() == pytest.approx(36 - np.pi * 0.25, rel=1e-3)
    assert (tmp_path / "particles.png").stat().st_size > 10_000
    assert (tmp_path / "T_final.png").stat().st_size > 10_000


@pytest.mark.parametrize("distribution,laplacian", [
    ("lattice", "brookshaw"), ("lattice", "corrected"), ("mesh", "conservative"),
    ("random", "conservative"),
])
@pytest.mark.parametrize("geometry", ["square_with_hole", "spline_with_cavity"])
def test_random_field_relaxes_without_growth(geometry, distribution, laplacian):
    # Brookshaw's weights are not symmetric: on mesh and random particles the mean drifts by
    # up to 3 % (README); the volume-symmetrized fluxes conserve it exactly.
    ds = heat_run(f"geometry={geometry}", "scene.initial=random", f"particles={distribution}",
                  "kernel=mls_s4", "kernel.h=3.0", "scene.seed=3",
                  f"kernel.laplacian={'corrected' if laplacian == 'corrected' else 'brookshaw'}",
                  f"scene.conservative={laplacian == 'conservative'}")
    mean, top, bottom = ds["mean"].values, ds["max"].values, ds["min"].values
    assert (bottom[0], top[0]) == (0.0, 1.0)  # the initial field is scaled to [0, 1]
    assert abs(mean[-1] / mean[0] - 1) < 0.01
    assert top.max() <= top[0] + 0.01 and bottom.min() >= bottom[0] - 0.01
    assert top[-1] - bottom[-1] < 0.5 * (top[0] - bottom[0])  # it did relax


def test_conservative_laplacian_conserves_the_mean_exactly():
    ds = heat_run("geometry=spline_with_cavity", "scene.initial=random", "particles=mesh",
                  "kernel=mls_s4", "scene.conservative=true", "particles.spacing=0.25")
    assert np.ptp(ds["mean"].values) < 1e-12


def test_growing_modes_stop_the_run_before_any_step(monkeypatch):
    def no_steps(*args, **kwargs):
        raise AssertionError("stepped an operator with growing modes")

    monkeypatch.setattr(heat.linear, "forward_euler", no_steps)
    growing = r"grow at any dt: largest real part of its spectrum [0-9.]+ > 0"
    with pytest.raises(NumericalError, match=growing):
        heat_run(*NEAR_FLAT_DISK_LATTICE, "kernel.max_spread=null")


# near-flat RBF-GE on lattice points cut by the disk's wall: with every row at gamma = 0.01
# a mode grows (max Re(lambda) = 8.7); a few rows next to the wall have spread > 2
NEAR_FLAT_DISK_LATTICE = ("geometry=disk", "particles=lattice", "particles.spacing=0.15",
                          "kernel=rbf_ge", "gamma=0.01")


def test_refitting_oscillating_rows_removes_the_growing_modes():
    ds = heat_run(*NEAR_FLAT_DISK_LATTICE)
    assert float(ds.max_real_eigenvalue) <= 1e-9 * float(ds.spectral_radius)
    assert abs(float(ds.amplitude_error)) < 0.02  # J0 mode's decay, as for the other families


def test_a_dt_above_the_bound_is_refused_with_the_bound():
    with pytest.raises(ConfigError, match=r"dt = 1 is not allowed: above .* dt <= "):
        heat_run("particles.spacing=0.5", "dt=1.0")


@pytest.mark.parametrize("overrides,key", [
    (["geometry=square_with_hole", "geometry.hole_radius=4"], "geometry.hole_radius"),
    (["particles.spacing=2.0"], "particles.spacing"),
    (["particles=random", "particles.jitter=0.7"], "particles.jitter"),
    (["geometry=square_with_hole"], "scene.initial"),
    (["particles.structured=true"], "particles.structured"),
    (["boundary.ghosts=none"], "boundary.ghosts"),
    (["kernel.max_spread=0.5"], "kernel.max_spread"),
    (["kernel.refit_steps=-1"], "kernel.refit_steps"),
])
def test_bad_values_name_their_key(overrides, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        validate(composed("scene=heat", *overrides))


def cli(*args, cwd):
    # the checkout's sphpf, not whichever one the environment has installed
    env = dict(os.environ, HYDRA_FULL_ERROR="0",
               PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    return subprocess.run([sys.executable, "-m", "sphpf.run", "scene=heat", *args], cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("overrides,key", [
    (["geometry=square_with_hole", "geometry.hole_centre=[5.8,3.0]"], "geometry.hole_centre"),
    (["geometry=square", "particles=mesh", "geometry.mesh_size=2.0"], "geometry.mesh_size"),
    (["geometry=spline_with_cavity", "geometry.outline=[[0,0],[1,1],[2,2]]",
      "geometry.cavity=null", "scene.initial=random"], "geometry.outline"),
])
def test_bad_domains_fail_with_one_line_naming_the_key(tmp_path, overrides, key):
    result = cli(*overrides, "hydra.run.dir=" + str(tmp_path / "run"), cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sphpf: error: ") and key in lines[0]
    assert "Traceback" not in result.stderr + result.stdout
    assert (tmp_path / "run" / "error.txt").exists()
