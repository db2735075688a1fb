"""The entry point: Hydra composition, the result-file contract, one-line errors."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from conftest import composed

from sphpf.io import load
from sphpf.runner import run


def test_top_level_gamma_reaches_the_kernel():
    config = composed("kernel=rbf_imq", "gamma=0.5")
    assert config.kernel.family == "rbf_imq" and config.kernel.gamma == 0.5


@pytest.mark.parametrize("overrides,needs", [
    (["scene=peaks", "particles.n=21"], "interpolants"),
    (["scene=diffusion_1d", "kernel=mls_s4"], "interpolants, heat"),
])
def test_result_file_contract(tmp_path, overrides, needs):
    path = run(composed(*overrides), tmp_path)
    ds = load(path)
    for key in ("sphpf_version", "scene", "kernel", "wall_seconds", "config", "config_hash"):
        assert key in ds.attrs
    # Numba's compile seconds of the run: a part of its wall time (0 with a warm cache)
    assert 0.0 <= ds.attrs["compile_seconds"] <= ds.attrs["wall_seconds"]
    # the process's CPU seconds over the run: no more than its wall time on every core
    assert 0.0 < ds.attrs["cpu_seconds"] <= ds.attrs["wall_seconds"] * os.cpu_count()
    assert ds.attrs["scene_needs"] == needs
    assert yaml.safe_load(ds.attrs["config"])["scene"]["name"] == ds.attrs["scene"]
    if ds.attrs["scene"] == "peaks":
        for name in ("rel_error_dfdx", "rel_error_dfdy", "build_seconds", "n_particles"):
            assert ds[name].ndim == 0 and "long_name" in ds[name].attrs
        assert "time" not in ds.dims  # no time loop for peaks
    else:
        assert ds.f.dims == ("time", "particle") and ds.f_exact.dims == ("time", "particle")
        for name in ("f_fd", "x", "max_abs_error", "max_abs_error_fd"):
            assert name in ds.variables and "units" in ds[name].attrs
    assert not list(tmp_path.glob("*.tmp"))


def cli(*args, cwd):
    # the checkout's sphpf, not whichever one the environment has installed
    env = dict(os.environ, HYDRA_FULL_ERROR="0",
               PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    return subprocess.run([sys.executable, "-m", "sphpf.run", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("override,key", [
    ("gamma=-1", "gamma"), ("particles.n=2", "particles.n"), ("kernel.degree=7", "kernel.degree"),
])
def test_bad_value_fails_with_one_line_naming_the_key(tmp_path, override, key):
    result = cli(override, "hydra.run.dir=" + str(tmp_path / "run"), cwd=tmp_path)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"sphpf: error: {key} = ")
    assert "Traceback" not in result.stderr + result.stdout
    assert (tmp_path / "run" / "error.txt").exists()


def test_default_job_is_a_seed_in_the_disk_with_near_flat_rbf():
    config = composed(base=())
    assert (config.scene.name, config.geometry.name, config.particles.distribution) == \
        ("seed", "disk", "mesh")
    assert (config.kernel.family, config.kernel.gamma, config.solver.name) == \
        ("rbf_ge", 0.01, "sph_pfm")


def test_default_job_steps_psi_on_the_band_at_the_full_runs_resolution():
    """scene=seed's default is narrow_band=dendrite: band nodes at 2 eps_bar (the full run's
    0.02) over domain particles at 0.04; narrow_band=off and solver=fd keep psi on every
    particle / cell at 0.02; a spacing given is taken as given."""
    from sphpf.scenes.dendrite import band_on, band_spacing, scene_spacing

    config = composed(base=())
    nb = config.narrow_band
    assert (band_on(config), nb.kernel, nb.stencil, nb.fine_heat) == \
        (True, "mls_s4", "isotropic", True)
    assert (scene_spacing(config), band_spacing(config)) == pytest.approx((0.04, 0.02))
    for overrides in (("narrow_band=off",), ("solver=fd",)):
        config = composed(*overrides, base=())
        assert not band_on(config) and scene_spacing(config) == pytest.approx(0.02)
    config = composed("narrow_band.spacing=0.01", base=())
    assert (scene_spacing(config), band_spacing(config)) == pytest.approx((0.02, 0.01))
    config = composed("particles.spacing=0.06", base=())
    assert (scene_spacing(config), band_spacing(config)) == pytest.approx((0.06, 0.03))
    config = composed("model.eps_bar=0.015", base=())
    assert (scene_spacing(config), band_spacing(config)) == pytest.approx((0.06, 0.03))


def test_default_job_composition_runs_coarse(tmp_path):
    # the default job's path end to end, coarser and shorter (the whole job: the next test)
    result = cli("particles.spacing=0.08", "narrow_band.spacing=0.02", "t_end=0.005",
                 "hydra.run.dir=" + str(tmp_path / "run"), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    ds = load(Path(tmp_path / "run" / "result.nc"))
    assert (ds.attrs["scene"], ds.attrs["kernel"], ds.attrs["status"]) == \
        ("seed", "rbf_ge", "completed")
    assert (ds.attrs["narrow_band"], ds.attrs["band_kernel"]) == ("on", "mls_s4")


def test_default_job_grows_a_four_armed_dendrite_in_the_disk(tmp_path):
    # the whole default job: about 10 s with the band (the full-domain run's 46 s was slow)
    result = cli("hydra.run.dir=" + str(tmp_path / "run"), "cache.enabled=false", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    ds = load(Path(tmp_path / "run" / "result.nc"))
    assert ds.attrs["arm_count"] == 4 and float(ds.t[-1]) == pytest.approx(0.2, abs=1e-4)
    # the project's converged reference at t = 0.2 is 2.1062 (FD extrapolated, README); the
    # band's tip is 0.9 % short of it (the full run's 1.0 %)
    assert ds.attrs["narrow_band"] == "on"
    assert float(ds.tip_distance[-1]) == pytest.approx(2.1062, rel=0.02)
    # the growth screen resolves 1 / (k t_end): a mode it can miss grows e-fold by t = 0.2
    assert ds.attrs["growth_screen"] == pytest.approx(1.0 / 0.2, rel=1e-9)


def test_a_scene_runs_with_one_blas_thread(tmp_path, monkeypatch):
    """Numba's threads hold the cores during a run: OpenBLAS threads spinning after a numpy
    dot between two parallel kernels took a core from them (a band run: 27 s against 12 s).
    The runner limits BLAS to one thread for the scene, and restores the limit after it."""
    import dataclasses

    from threadpoolctl import threadpool_info

    import sphpf.runner as runner

    def blas_threads():
        return [pool["num_threads"] for pool in threadpool_info()
                if pool["user_api"] == "blas"]

    before = blas_threads()
    seen = []
    peaks = runner.SCENES["peaks"]

    def recording_run(config):
        seen.extend(blas_threads())
        return peaks.run(config)

    monkeypatch.setitem(runner.SCENES, "peaks", dataclasses.replace(peaks, run=recording_run))
    run(composed("scene=peaks", "particles.n=21"), tmp_path)
    assert seen and set(seen) == {1}
    assert blas_threads() == before
