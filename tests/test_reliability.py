"""Nothing half-written, checkpoints and resume (a real process killed with SIGKILL or
stopped with SIGTERM at a step drawn from a seeded generator), skipping complete results,
reproducibility, validation before allocation."""

import math
import os
import random
import re
import signal
import subprocess
import sys
import time
import zlib
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import composed

from sphpf import ConfigError
from sphpf.identity import config_hash, to_yaml
from sphpf.io import Checkpoints, atomic_path, checkpoint_attrs, checkpoints, load
from sphpf.runner import run, validate

DIAGNOSTICS = ("solid_fraction", "tip_distance", "tip_distance_arm", "wall_gap", "psi_min",
               "psi_max", "step", "t", "psi", "T")
# Long enough to be killed mid-loop, small enough to stay a few seconds (mls_s4 on a 1.2 box).
BASE = ["geometry=square", "particles=lattice", "geometry.length=1.2", "output.every=500",
        "output.checkpoint_every=50", "output.plot=false"]
KILLABLE = {
    "sph_pfm": [*BASE, "solver=sph_pfm", "particles.spacing=0.04", "kernel=mls_s4", "steps=6000"],
    "fd": [*BASE, "solver=fd", "particles.spacing=0.02", "steps=8000"],
    # narrow band: rebuilds at steps 8 ... 337 (10 of them), so a kill in the first half
    # (50 <= step < 300) has rebuilds before and after it; a record every 50 steps
    "band": [*[a for a in BASE if not a.startswith("output.every=")], "output.every=50",
             "solver=sph_pfm", "particles.spacing=0.04", "kernel=mls_s4", "narrow_band=on",
             "narrow_band.spacing=0.02", "steps=600"],
    # the Karma-Rappel band loop (scene=kr_steady_tip, as pfhub_bm3 narrow_band=on), with
    # U on the band (its state is the coarse loop's plus U on the key grid): records every
    # 30 steps, rebuilds along the way
    "kr": ["scene=kr_steady_tip", "narrow_band.spacing=0.8", "geometry.length=60", "steps=800",
           "narrow_band.fine_heat=true",
           "scene.velocity_window=20", "output.checkpoint_every=50", "output.plot=false",
           "cache.enabled=false"],
}
# what a resumed band run may differ in: wall-clock seconds
WALL_CLOCK = ("elapsed", "rebuild_seconds")


def test_atomic_path_leaves_the_old_file_or_the_whole_new_one(tmp_path):
    target = tmp_path / "report.md"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("crash while writing")
    assert target.read_text() == "old" and sorted(os.listdir(tmp_path)) == ["report.md"]
    with atomic_path(target) as tmp:
        tmp.write_text("new")
    assert target.read_text() == "new" and sorted(os.listdir(tmp_path)) == ["report.md"]


def test_checkpoints_keep_the_last_two(tmp_path):
    store = Checkpoints(tmp_path, 10, {"config_hash": "abc"})
    assert [store.due(s) for s in (0, 5, 10, 20)] == [False, False, True, True]
    for step in (10, 20, 30, 40):
        store.save(step, {"psi": np.full(3, float(step))})
    kept = checkpoints(tmp_path)
    assert [checkpoint_attrs(p)["step"] for p in kept] == [30, 40]
    assert checkpoint_attrs(kept[-1])["config_hash"] == "abc"


def cli(*args, cwd, **kwargs):
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    return subprocess.Popen([sys.executable, "-m", "sphpf.run", *args], cwd=cwd, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            **kwargs)


def diagnostics_difference(a, b) -> float:
    worst = 0.0
    for name in DIAGNOSTICS:
        x, y = np.asarray(a[name].values, float), np.asarray(b[name].values, float)
        assert x.shape == y.shape, name
        assert np.array_equal(np.isnan(x), np.isnan(y)), name
        finite = np.isfinite(x)
        worst = max(worst, float(np.abs(x[finite] - y[finite]).max(initial=0.0)))
    return worst


def kill_seed(solver, signum) -> int:
    """The seed of the kill step's draw: fixed for each solver and signal (a failure
    reproduces), SPHPF_KILL_SEED to draw another."""
    override = os.environ.get("SPHPF_KILL_SEED")
    if override:
        return int(override)
    return zlib.crc32(f"{solver}:{signal.Signals(signum).name}".encode())


def kill_at_a_random_step(solver, tmp_path, signum):
    """Start the CLI, kill it with ``signum`` once its checkpoints pass a step drawn from
    :func:`kill_seed`'s generator, and return (the run directory, the seed of the draw, the
    step the kill followed, the exit code, stderr)."""
    seed = kill_seed(solver, signum)
    draw = random.Random(seed)
    steps = int(next(a for a in KILLABLE[solver] if a.startswith("steps=")).split("=")[1])
    every = 50
    target = draw.randrange(every, steps // 2, every)
    print(f"{solver}: {signal.Signals(signum).name} after step {target} (seed {seed}; "
          f"SPHPF_KILL_SEED={seed} draws it again)")
    run_dir = tmp_path / "run"
    process = cli(*KILLABLE[solver], f"hydra.run.dir={run_dir}",
                  cwd=tmp_path)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and process.poll() is None:
        done = [checkpoint_attrs(p) for p in checkpoints(run_dir)]
        if any(a and a["step"] >= target for a in done):
            time.sleep(draw.uniform(0, 0.05))  # land between checkpoints
            process.send_signal(signum)
            break
        time.sleep(0.002)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode != 0, f"the run ended before the kill (seed {seed}): make it longer"
    return run_dir, seed, target, process.returncode, stderr


def band_difference(a, b) -> float:
    """Every variable of a band result (records, band records, snapshots, the rebuild log,
    the final contour) but the wall-clock ones must be equal bit for bit: the largest
    difference (0.0), after asserting it."""
    worst = 0.0
    for name in [*a.data_vars, *a.coords]:
        if name in WALL_CLOCK:
            continue
        x, y = a[name].values, b[name].values
        assert x.shape == y.shape, name
        assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), name
        if x.dtype.kind in "fiu" and x.size:
            worst = max(worst, float(np.nanmax(np.abs(x.astype(float) - y), initial=0.0)))
    for key in ("steps", "arm_count", "band_rows_built", "band_dt_psi", "band_substeps"):
        assert a.attrs.get(key) == b.attrs.get(key), key
    return worst


# ~20-35 s each on 2 loaded cores (two CLI starts and two loops): in the default suite,
# because CI must show that a killed run resumes to the same numbers
# the band's and kr's kills in the default suite (every variable bit for bit); the particles'
# and the grid's in the slow one (their resume is the same driver path, which the default
# suite also takes through a real process by SIGTERM for fd and band, and in process for
# the particles in test_integrators' stop-and-resume cases)
@pytest.mark.parametrize("solver", [pytest.param("sph_pfm", marks=pytest.mark.slow),
                                    pytest.param("fd", marks=pytest.mark.slow), "band", "kr"])
def test_sigkill_then_resume_equals_an_uninterrupted_run(solver, tmp_path):
    base = () if solver == "kr" else ("geometry=square", "particles=lattice")
    reference = load(run(composed(*KILLABLE[solver], base=base), tmp_path / "ref"))
    run_dir, seed, target, code, _ = kill_at_a_random_step(solver, tmp_path, signal.SIGKILL)
    assert code == -signal.SIGKILL
    assert not (run_dir / "result.nc").exists()  # nothing that looks finished
    assert checkpoints(run_dir), "no checkpoint survived the kill"
    resumed = cli(*KILLABLE[solver], "resume=true",
                  f"hydra.run.dir={run_dir}", cwd=tmp_path)
    _, stderr = resumed.communicate(timeout=240)
    assert resumed.returncode == 0, stderr
    ds = load(run_dir / "result.nc")
    assert ds.attrs["status"] == "completed"
    assert ds.attrs["resumed_from_step"] >= target, (seed, ds.attrs["resumed_from_step"])
    difference = 0.0 if solver == "kr" else diagnostics_difference(ds, reference)
    if solver in ("band", "kr"):  # every variable, bit for bit
        difference = max(difference, band_difference(ds, reference))
    print(f"{solver}: killed after step {target} (seed {seed}), resumed from step "
          f"{ds.attrs['resumed_from_step']}: max diagnostics difference {difference:.3g}")
    assert difference <= 1e-12
    assert not checkpoints(run_dir)  # the complete result holds everything


# in the default suite: the stop-and-resume path a cluster's scheduler takes
@pytest.mark.parametrize("solver", ["fd", "band"])
def test_sigterm_checkpoints_exits_143_and_resumes(solver, tmp_path):
    run_dir, seed, target, code, stderr = kill_at_a_random_step(solver, tmp_path,
                                                                 signal.SIGTERM)
    assert code == 128 + signal.SIGTERM, stderr
    assert stderr.strip().startswith("sphpf: error: ") and "SIGTERM" in stderr
    stopped = load(run_dir / "result.nc")
    assert stopped.attrs["status"].startswith("interrupted")
    # the stop checkpoints the step it stopped at (between periodic ones)
    stopped_at = int(re.search(r"interrupted at step (\d+)", stopped.attrs["status"]).group(1))
    assert max(checkpoint_attrs(p)["step"] for p in checkpoints(run_dir)) == stopped_at
    resumed = cli(*KILLABLE[solver], "resume=true", f"hydra.run.dir={run_dir}",
                  cwd=tmp_path)
    assert resumed.wait(timeout=240) == 0
    reference = load(run(composed(*KILLABLE[solver]), tmp_path / "ref"))
    ds = load(run_dir / "result.nc")
    assert diagnostics_difference(ds, reference) <= 1e-12
    if solver == "band":
        assert band_difference(ds, reference) == 0.0


SHORT = ["geometry.length=1.2", "particles.spacing=0.08", "kernel=mls_s4", "steps=40",
         "output.every=10", "output.checkpoint_every=10", "output.plot=false"]


def test_resume_refuses_a_checkpoint_of_another_config_naming_the_keys(tmp_path):
    other = composed(*SHORT, "model.delta=0.03", "t_end=0.01")
    Checkpoints(tmp_path, 10, {"config_hash": config_hash(other), "config": to_yaml(other)}) \
        .save(10, {"psi": np.zeros(1)})
    with pytest.raises(ConfigError, match=r"differing keys: model\.delta, t_end"):
        run(composed(*SHORT, "resume=true"), tmp_path)


@pytest.mark.parametrize("other, keys", [("narrow_band=off", "narrow_band.enabled"),
                                         ("narrow_band.tol=0.002", "narrow_band.tol")])
def test_a_band_run_refuses_a_checkpoint_of_another_config(other, keys, tmp_path):
    """A band run in a directory holding the full run's checkpoint, or a band's of another
    tolerance, refuses it naming the key (before anything is built)."""
    band = [*[a for a in SHORT if not a.startswith("particles.spacing=")],
            "particles.spacing=0.04", "narrow_band=on", "narrow_band.spacing=0.02"]
    config = composed(*band, other)
    Checkpoints(tmp_path, 10, {"config_hash": config_hash(config), "config": to_yaml(config)}) \
        .save(10, {"psi": np.zeros(1)})
    with pytest.raises(ConfigError, match=rf"differing keys: {keys.replace('.', '[.]')}\)"):
        run(composed(*band, "resume=true"), tmp_path)


def test_resume_and_checkpoint_cadence_do_not_change_the_hash():
    assert config_hash(composed(*SHORT)) == config_hash(
        composed(*SHORT, "resume=true", "output.checkpoint_every=7"))
    assert config_hash(composed(*SHORT)) != config_hash(composed(*SHORT, "seed=1"))


def test_a_complete_result_is_skipped_and_others_rerun(tmp_path):
    config = composed("scene=peaks", "particles.n=21")
    path = run(config, tmp_path)
    stamp = path.stat().st_mtime_ns
    assert run(composed("scene=peaks", "particles.n=21"), tmp_path).stat().st_mtime_ns == stamp
    run(composed("scene=peaks", "particles.n=23"), tmp_path)  # another config: rerun
    assert load(path).attrs["config_hash"] == config_hash(composed("scene=peaks",
                                                                   "particles.n=23"))
    # an interrupted result of the same config reruns too
    ds = load(path)
    ds.attrs["status"] = "interrupted at step 3"
    from sphpf.io import save

    save(ds, path)
    stamp = path.stat().st_mtime_ns
    run(composed("scene=peaks", "particles.n=23"), tmp_path)
    assert path.stat().st_mtime_ns != stamp and load(path).attrs["status"] == "completed"


@pytest.mark.parametrize("scene,overrides", [
    ("seed", ["particles=random", "particles.jitter=0.3", "particles.seed=4"]),
    ("multi_seed", ["particles=random", "particles.jitter=0.3", "scene.count=3",
                    "scene.min_gap=0.3", "seed=5"]),
])
def test_same_config_gives_bit_identical_diagnostics(scene, overrides, tmp_path):
    # <= 4000 particles: the spectrum check takes its dense (deterministic) path
    args = [f"scene={scene}", *SHORT, "steps=60", *overrides]
    a, b = (load(run(composed(*args), tmp_path / name)) for name in "ab")
    for name in ("tip_distance", "solid_fraction", "psi", "T", "dt"):
        assert np.array_equal(a[name].values, b[name].values, equal_nan=True), name
    assert float(a.solid_fraction[-1]) > float(a.solid_fraction[0])  # it did grow
    for key in ("numpy_version", "numba_version", "numba_threads", "cpu_model"):
        assert a.attrs[key] == b.attrs[key]
    # and the randomness is the configured seed's: another seed moves the particles
    other = load(run(composed(*args, "particles.seed=9"), tmp_path / "c"))
    assert not np.array_equal(a.x.values, other.x.values)


def test_a_spacing_of_1e_6_on_the_disk_is_refused_by_its_estimate_before_any_particle(
        monkeypatch):
    """The refusal comes from the count estimated from the domain's area (1.25 pi R^2 /
    spacing^2 for the disk of radius 3), not from meshing or drawing the particles: every
    particle generator is replaced by one that fails the test. (How long the refusal takes
    is not a unit test's business.)"""
    from sphpf import particles
    from sphpf.discretization import components

    def no_particles(*args, **kwargs):
        raise AssertionError("made particles before refusing")

    monkeypatch.setattr(particles, "mesh_vertices", no_particles)
    for name in list(particles.DISTRIBUTIONS):
        monkeypatch.setitem(particles.DISTRIBUTIONS, name, no_particles)
    estimates = []

    def spy(count, key, value, *per_particle):
        estimates.append((count, key, value))
        return check(count, key, value, *per_particle)

    check = components.check_particle_count
    monkeypatch.setattr(components, "check_particle_count", spy)
    config = composed("particles.spacing=1e-6", base=())
    with pytest.raises(ConfigError, match=r"particles.spacing = 1e-06 .* particles, about "
                                          r".* GiB .* memory available"):
        validate(config)
    [(count, key, value)] = estimates
    assert (key, value) == ("particles.spacing", 1e-6)
    assert count == pytest.approx(1.25 * math.pi * 3.0**2 / 1e-12, rel=1e-3)


def test_resume_finds_the_checkpoint_of_a_previous_dated_run(tmp_path):
    """`python -m sphpf.run resume=true` lands in a new dated directory beside the old."""
    old = composed(*SHORT)
    arrays_run = tmp_path / "2026-01-01_00-00-00"
    Checkpoints(arrays_run, 10, {"config_hash": config_hash(old), "config": to_yaml(old)})
    from sphpf.runner import resume_state

    assert resume_state(old, tmp_path / "2026-01-02_00-00-00", config_hash(old)) is None
    store = Checkpoints(arrays_run, 10, {"config_hash": config_hash(old),
                                         "config": to_yaml(old)})
    store.save(20, {"psi": np.ones(2)})
    found = resume_state(old, tmp_path / "2026-01-02_00-00-00", config_hash(old))
    assert found is not None and found[1]["step"] == 20
    assert yaml.safe_load(found[1]["config"])["kernel"]["family"] == "mls_s4"


def test_resume_is_refused_for_a_scene_that_writes_no_checkpoints(tmp_path):
    # starting over silently would look like a resume that lost nothing
    config = composed("scene=peaks", "resume=true")
    with pytest.raises(ConfigError, match="scene peaks writes no checkpoints"):
        run(config, tmp_path)
    assert not (tmp_path / "result.nc").exists()
