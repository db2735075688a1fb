"""Every study in experiments/ composes and runs at a smoke size."""

from pathlib import Path

import numpy as np
import pytest
from conftest import report_module
from hydra import compose, initialize_config_dir

import sphpf.run as entry
from sphpf.io import load
from sphpf.runner import run

EXPERIMENTS = sorted(p.stem for p in (Path(entry.CONF_DIR).parent / "experiments").glob("*.yaml"))
# per scene: the smallest size that still means something
SMALL_DENDRITE = ["particles.spacing=0.1", "t_end=0.005"]
SMOKE = {"peaks": ["particles.n=11"], "diffusion_1d": ["t_end=10"],
         "seed": SMALL_DENDRITE, "multi_seed": SMALL_DENDRITE, "planar": SMALL_DENDRITE,
         "pfhub_bm3": ["geometry.length=48", "t_end=20"],
         "kr_steady_tip": ["geometry.length=40", "t_end=30", "scene.velocity_window=20"]}
# per study whose sweep's first job is a particle run on speed_vs_error's 6 x 6 square: the
# square shrunk (its first job would take 20 s even at the smoke spacing)
SMOKE_STUDY = {name: ["geometry.length=1.2"] for name in
               ("speed_vs_error_integrators", "speed_vs_error_bands")}
# the bands' study puts its band at half the particles' spacing: at the smoke spacing (0.1)
# that is coarser than 2 nodes a interface width, so the band stays at 0.02
SMOKE_STUDY["speed_vs_error_bands"].append("narrow_band.spacing=0.02")
# the Gauss band's points are the mesh's Gauss points: the smoke spacing's mesh (0.1) leaves
# fewer than two a interface width, so the mesh stays at 0.04 on a disk of radius 1
SMOKE_STUDY["narrow_band_gauss"] = ["particles.spacing=0.04", "geometry.radius=1.0",
                                    "geometry.centre=[1.0,1.0]"]
# the 3D study's octant must be a whole number of its heat particles' 3.2 W0 (and hold its
# 10 W0 seed): the 32 W0 cube to t = 10
SMOKE_STUDY["kr_steady_tip_3d"] = ["geometry.length=32", "geometry.width=null", "t_end=10",
                                   "scene.record_interval=2", "scene.velocity_window=5"]


def smoke_overrides(name: str, scene: str) -> list[str]:
    """The scene's smoke overrides, a study's own replacing those of the same key."""
    merged = {item.split("=", 1)[0]: item for item in SMOKE.get(scene, [])}
    merged.update({item.split("=", 1)[0]: item for item in SMOKE_STUDY.get(name, [])})
    return list(merged.values())
STUDIES = {"approximation", "diffusion_1d", "shape_parameter", "kernels", "grid_anisotropy",
           "particle_distribution", "pf_parameters", "multi_seed", "irregular_domain",
           "speed_vs_error", "time_step"}


def test_experiments_are_found():
    """Every study of the paper's section 4 is an experiment with a report script."""
    assert STUDIES | {"build_scaling"} <= set(EXPERIMENTS)
    reports = Path(entry.CONF_DIR).parent / "reports"
    assert all((reports / f"{name}.py").is_file() for name in STUDIES | {"build_scaling"})


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_experiment_composes_and_runs_at_smoke_size(name, tmp_path):
    with initialize_config_dir(config_dir=str(entry.CONF_DIR), version_base="1.3"):
        cfg = compose(config_name="config", overrides=[f"+experiment={name}"],
                      return_hydra_config=True)
        sweep = cfg.hydra.sweeper.params
        scene = cfg.scene.name
        # one job of the sweep: the first value of every swept key, at smoke size
        first = [f"{key}={str(values).split(',')[0]}" for key, values in sweep.items()]
        overrides = [f"+experiment={name}", *first, *smoke_overrides(name, scene)]
        cfg = compose(config_name="config", overrides=overrides)
    if name in STUDIES:  # the paper's studies put psi on every particle, as measured
        assert not cfg.narrow_band.enabled
    path = run(entry.to_config(cfg), tmp_path)
    assert load(path).attrs["scene"] == scene


def test_tips_report_tabulates_tips_and_the_orientation_difference(tmp_path):
    from conftest import composed

    tips = {}
    for theta0 in (0, 45):
        path = run(composed("scene=seed", "geometry.length=1.2", "particles.spacing=0.04",
                            "kernel=mls_s4", "t_end=0.1", f"model.theta0={theta0}"),
                   tmp_path / "sweep" / str(theta0))
        with load(path) as ds:
            tips[theta0] = float(np.interp(0.1, ds.t.values, ds.tip_distance.values))
    report = report_module("tips")
    report.main([str(tmp_path / "sweep")], reference=1.0)
    text = (tmp_path / "sweep" / "tips.md").read_text()
    assert "## Orientation" in text and (tmp_path / "sweep" / "tips_distance.png").exists()
    table, _ = report.read([str(tmp_path / "sweep")])
    assert sorted(table["tip 0.1"]) == pytest.approx(sorted(tips.values()))
    expected = 100 * (tips[45] - tips[0]) / tips[0]
    assert f"{expected:+.2f} %" in text
