"""Every study in experiments/ composes and runs at a smoke size."""

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

import sphpf.run as entry
from sphpf.io import load
from sphpf.runner import run

EXPERIMENTS = sorted(p.stem for p in (Path(entry.CONF_DIR).parent / "experiments").glob("*.yaml"))
# per scene: the smallest size that still means something
SMOKE = {"peaks": ["particles.n=11"],
         "seed": ["geometry.length=1.2", "particles.spacing=0.04", "t_end=0.005"]}


def test_experiments_are_found():
    assert {"peaks", "peaks_gamma", "build_scaling"} <= set(EXPERIMENTS)


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_experiment_composes_and_runs_at_smoke_size(name, tmp_path):
    with initialize_config_dir(config_dir=str(entry.CONF_DIR), version_base="1.3"):
        cfg = compose(config_name="config", overrides=[f"+experiment={name}"],
                      return_hydra_config=True)
        sweep = cfg.hydra.sweeper.params
        scene = cfg.scene.name
        # one job of the sweep: the first value of every swept key, at smoke size
        first = [f"{key}={str(values).split(',')[0]}" for key, values in sweep.items()]
        overrides = [f"+experiment={name}", *first, *SMOKE.get(scene, [])]
        cfg = compose(config_name="config", overrides=overrides)
    path = run(entry.to_config(cfg), tmp_path)
    assert load(path).attrs["scene"] == scene
