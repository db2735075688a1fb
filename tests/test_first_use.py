"""What a new user meets first: ``--help`` lists the options a user picks, a scene's bare
default runs its documented default within the memory guard, an output or cache directory
that cannot be written is one line naming the key (or, for the cache, a warning and a run
without it), and a damaged checkpoint is named before the older one is used."""

import logging
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import composed

from sphpf import ConfigError, NumericalError
from sphpf.identity import config_hash
from sphpf.io import Checkpoints, checkpoints, load
from sphpf.runner import resume_state, run, validate

ROOT = Path(__file__).parents[1]
CONF = ROOT / "conf"


def cli(*args, cwd):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "sphpf.run", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def help_groups(text: str) -> dict[str, list[str]]:
    section = text.split("== Configuration groups ==")[1].split("== Config ==")[0]
    return {line.split(": ", 1)[0]: line.split(": ", 1)[1].split(", ")
            for line in section.splitlines() if re.match(r"^[\w/]+: ", line)}


@pytest.fixture(scope="module")
def help_text(tmp_path_factory):
    result = cli("--help", cwd=tmp_path_factory.mktemp("help"))
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_help_lists_no_schema_entry(help_text):
    """The schemas registered for type checking (``base_kernel``, ``base_disk``, ...) are not
    options: none is listed, and every group's files in conf/ are."""
    from hydra.core.config_store import ConfigStore

    import sphpf.run  # noqa: F401  (registers the schemas)

    groups = help_groups(help_text)
    schemas = {name.removesuffix(".yaml") for group in ("kernel", "geometry", "scene", "model")
               for name in ConfigStore.instance().list(group)}
    assert {"base_kernel", "base_disk", "base_seed", "base_kobayashi"} <= schemas
    assert not schemas & {option for options in groups.values() for option in options}
    for folder in (p for p in CONF.iterdir() if p.is_dir() and p.name != "hydra"):
        assert groups[folder.name] == sorted(p.stem for p in folder.glob("*.yaml"))
    assert "scene:\n  name: seed" in help_text  # the composed default config follows


def test_every_option_help_lists_composes(help_text):
    """Each option listed is one a user can pick: ``group=option`` composes (``+group=`` for
    a group the default config does not hold: experiment, method, pf_case, plot)."""
    import yaml

    defaults = yaml.safe_load((CONF / "config.yaml").read_text())["defaults"]
    in_default = {next(iter(entry)) for entry in defaults if isinstance(entry, dict)}
    for group, options in help_groups(help_text).items():
        for option in options:
            prefix = "" if group in in_default else "+"
            composed(f"{prefix}{group}={option}", base=())


def test_pfhub_bm3_bare_default_is_the_converged_band_run():
    """``scene=pfhub_bm3`` alone is the study's converged member (band 0.8 W0 over heat
    particles at 2.4 W0, MLS-S4, U on the band, isotropic stencil; docs: scene pfhub_bm3),
    the same config hash, and passes every check the run makes first (the memory guard)."""
    bare = composed("scene=pfhub_bm3", base=())
    converged = composed("+experiment=pfhub_bm3", "narrow_band.spacing=0.8", base=())
    assert config_hash(bare) == config_hash(converged)
    assert (bare.kernel.family, bare.narrow_band.enabled, bare.narrow_band.fine_heat,
            bare.narrow_band.stencil, bare.narrow_band.spacing, bare.particles.spacing) == \
        ("mls_s4", True, True, "isotropic", 0.8, 2.4)
    validate(bare)
    # the whole square stays where the user asks for it, at its own null spacing
    whole = composed("scene=pfhub_bm3", "narrow_band=off", "particles=lattice", base=())
    assert not whole.narrow_band.enabled and whole.particles.spacing is None


@pytest.mark.parametrize("mode", ["run", "sweep"])
def test_an_output_directory_that_cannot_be_made_is_one_line_naming_the_key(mode, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")  # a directory cannot be made below a file, even by root
    args = ["scene=peaks", "particles=lattice", "particles.n=21", "output.plot=false",
            "cache.enabled=false"]
    if mode == "run":
        result = cli(*args, f"hydra.run.dir={blocker}/out", cwd=tmp_path)
        key = "hydra.run.dir"
    else:
        result = cli("-m", *args, f"hydra.sweep.dir={blocker}/sweep", cwd=tmp_path)
        key = "hydra.sweep.dir"
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(f"sphpf: error: {key} = '{blocker}/")
    assert "Not a directory" in lines[0]


def test_an_unwritable_cache_directory_is_a_warning_and_a_run_without_it(tmp_path, caplog):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    small = ["scene=heat", "particles.spacing=0.25", "kernel=mls_s4", "output.plot=false"]
    with caplog.at_level(logging.WARNING, logger="sphpf.discretization.cache"):
        path = run(composed(*small, "cache.enabled=true", f"cache.dir={blocker}/cache"),
                   tmp_path / "unwritable")
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and warnings[0].startswith(f"cache.dir = '{blocker}/cache'")
    without = load(path)
    assert without.attrs["discretization_cache"] == "off"
    off = load(run(composed(*small, "cache.enabled=false"), tmp_path / "off"))
    assert np.array_equal(without.T.values, off.T.values)  # the same run as with it off


@pytest.mark.parametrize("damage", ["overwritten", "truncated"])
def test_a_damaged_newest_checkpoint_is_named_before_the_older_one_is_used(damage, tmp_path,
                                                                             caplog):
    config = composed("t_end=0.01")
    digest = config_hash(config)
    store = Checkpoints(tmp_path, 10, {"config_hash": digest, "config": ""})
    for step in (10, 20):
        store.save(step, {"psi": np.full(3, float(step))})
    older, newest = checkpoints(tmp_path)
    data = newest.read_bytes()
    newest.write_bytes(b"not a checkpoint" if damage == "overwritten" else data[:len(data) // 2])
    with caplog.at_level(logging.WARNING, logger="sphpf.runner"):
        arrays, attrs = resume_state(config, tmp_path, digest)
    assert attrs["step"] == 10 and np.array_equal(arrays["psi"], np.full(3, 10.0))
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and str(newest) in warnings[0] and str(older) not in warnings[0]


def test_the_refusal_of_uniform_random_particles_names_the_way_out(tmp_path):
    # the disk's uniform random points at 0.1 give a growing mode (tests/test_relaxation.py)
    drawn = ["scene=heat", "geometry=disk", "particles=random", "particles.spacing=0.1",
             "kernel=mls_s4", "output.plot=false"]
    with pytest.raises(NumericalError, match=r"grow at any dt.*particles=relaxed"):
        run(composed(*drawn, base=()), tmp_path / "drawn")
    relaxed = [item.replace("=random", "=relaxed") for item in drawn]
    relaxed = load(run(composed(*relaxed, base=()), tmp_path / "relaxed"))
    assert relaxed.attrs["status"] == "completed"


@pytest.mark.parametrize("overrides,named", [
    (["model.eps_bar=2"], r"particles\.spacing \(null: 4 model\.eps_bar\)=8\.0 is too coarse"),
    (["narrow_band=off", "model.eps_bar=2"], r"\(null: 2 model\.eps_bar\)=4\.0 is too coarse"),
    (["particles.spacing=0.5"], r"narrow_band\.spacing \(null: half particles\.spacing\)"),
    (["scene=pfhub_bm3", "narrow_band=off", "particles=lattice", "model.W0=2000"],
     r"particles\.spacing \(null: 0\.4 model\.W0\)=800\.0 is too coarse"),
    (["scene=kr_steady_tip", "model.W0=0"], r"model\.W0 must be > 0"),
])
def test_a_refusal_of_a_derived_spacing_names_the_key_the_user_set(overrides, named):
    with pytest.raises(ConfigError, match=named):
        validate(composed(*overrides, base=()))


@pytest.mark.parametrize("overrides,named", [
    # a null scene.centre is the domain's centre: inside the hole of square_with_hole
    (["geometry=square_with_hole"], r"^scene\.centre \(null: the centre of the domain's "
     r"bounding box\) = \[3\.0, 3\.0\] is not allowed: .*set scene\.centre="),
    (["scene.centre=[3.0, 3.2]", "geometry=square_with_hole"],
     r"^scene\.centre = \[3\.0, 3\.2\] is not allowed: outside the domain"),
    # the domain the user shrank, not only the seed's default radius, is named
    (["geometry.radius=0.05"], r"^scene\.radius = 0\.1 is not allowed: .*geometry=disk.*"
     r"larger domain \(geometry\.\*\)"),
    (["scene=planar", "geometry=square", "geometry.length=0.3"],
     r"^scene\.height = 0\.3 is not allowed: .*geometry=square"),
    # the steady tip's window the user set, against the scene's default run length
    (["scene=kr_steady_tip", "scene.velocity_window=2500"],
     r"^scene\.velocity_window = 2500\.0 is not allowed: .*t_end \(null: the scene's 2000\)"),
    (["scene=kr_steady_tip", "t_end=50"], r"^t_end = 50\.0 is not allowed"),
    (["scene=kr_steady_tip", "scene.record_interval=60"],
     r"^scene\.velocity_window = 100\.0 is not allowed: .*scene\.record_interval = 60"),
    (["scene=pfhub_bm3", "geometry.length=10"], r"^scene\.radius = 8\.0 is not allowed: .*"
     r"geometry\.length / 2 = 5"),
    # the user's bad geometry.length before the default seed radius checked against it
    (["scene=pfhub_bm3", "geometry.length=-1"],
     r"^geometry\.length must be a positive number, got -1"),
    (["scene=kr_steady_tip", "geometry.length=0"],
     r"^geometry\.length must be a positive number, got 0"),
    # the band's spacing the user set, before the domain spacing derived from it
    (["narrow_band.spacing=-1"], r"^narrow_band\.spacing = -1\.0 is not allowed"),
    (["scene=pfhub_bm3", "narrow_band.spacing=-1"], r"^narrow_band\.spacing = -1\.0 is not"),
    # the steady tip's heat spacing follows model.W0 when null
    (["scene=kr_steady_tip", "model.W0=1e9"],
     r"^particles\.spacing \(null: 1\.6 model\.W0\)=1600000000\.0 is too coarse"),
    (["scene=kr_steady_tip", "narrow_band.rebuild_margin=1e9"],
     r"^narrow_band\.half_width = 1\.5 is not allowed: .*narrow_band\.rebuild_margin \(1e\+09\)"),
    # the band's spacing is in W0: the W0 the user set is named
    (["scene=pfhub_bm3", "model.W0=1e9"], r"^narrow_band\.spacing = 0\.8 is not allowed: .*"
     r"model\.W0 = 1e\+09"),
    # a snapshot time that is not a number (a TypeError in a comparison before)
    (["scene=diffusion_1d", "scene.snapshot_times=[0,bogus]"],
     r"^scene\.snapshot_times = \[0, 'bogus'\] is not allowed: a list of finite times >= 0"),
    (["scene=diffusion_1d", "scene.snapshot_times=[-1]"], r"^scene\.snapshot_times = \[-1\]"),
    # a domain too large for memory at the default spacing: the geometry is named too
    (["geometry.radius=1e9"], r"^particles\.spacing \(null: 4 model\.eps_bar\) = 0\.04 is not "
     r"allowed: .* memory available, in the domain of geometry=disk \(area 3\.14e\+18"),
])
def test_a_refusal_names_the_key_the_user_set(overrides, named):
    with pytest.raises(ConfigError, match=named):
        validate(composed(*overrides, base=()))
