"""The smallest studies at reduced size: run a few jobs of the experiment, build the report
from the result files (after deleting it), and check a number it states against the files."""

from pathlib import Path

import numpy as np
import pytest
from conftest import report_module
from hydra import compose, initialize_config_dir

import sphpf.run as entry
from sphpf.io import load
from sphpf.runner import run

ROOT = Path(entry.CONF_DIR).parent


def sweep(name: str, jobs: list[list[str]], out: Path) -> Path:
    """Run ``jobs`` (override lists) of experiment ``name`` into ``out/<k>``, as a sweep."""
    with initialize_config_dir(config_dir=str(entry.CONF_DIR), version_base="1.3"):
        configs = [compose(config_name="config", overrides=[f"+experiment={name}", *job])
                   for job in jobs]
    for k, cfg in enumerate(configs):
        run(entry.to_config(cfg), out / str(k))
    return out


def rebuild(name: str, out: Path) -> str:
    """Delete the study's report, rebuild it from the result files, return its text."""
    (out / "report.md").unlink(missing_ok=True)
    report_module(name).main([str(out)])
    return (out / "report.md").read_text()


@pytest.fixture(scope="module")
def approximation(tmp_path_factory):
    jobs = [[f"kernel={k}", f"particles.n={n}", "gamma=0.01"]
            for k in ("sph_wendland", "mls_s4") for n in (11, 21)]
    return sweep("approximation", jobs, tmp_path_factory.mktemp("approximation"))


def test_approximation_report_is_rebuilt_from_the_result_files(approximation):
    rebuild("approximation", approximation)
    text = rebuild("approximation", approximation)  # a second time: nothing left over counts
    errors = {}
    for path in sorted(approximation.glob("*/result.nc")):
        ds = load(path)
        if int(ds.n_particles) == 441:
            errors[ds.attrs["kernel"]] = float(ds.rel_error_dfdx)
    ratio = errors["sph_wendland"] / errors["mls_s4"]
    assert ratio > 1  # SPH-W less accurate than MLS-S4 (paper Fig. 10)
    assert f"(SPH-W) has {ratio:.0f}x the df/dx error" in text
    assert text.count("| completed |") == 4 and (approximation / "error_vs_n.png").is_file()


def test_diffusion_1d_report_is_rebuilt_from_the_result_files(tmp_path):
    out = sweep("diffusion_1d", [["kernel=rbf_ge", "scene.boundary=mirror"],
                                 ["kernel=mls_s4", "scene.boundary=parent"]], tmp_path)
    text = rebuild("diffusion_1d", out)
    ds = load(out / "0" / "result.nc")
    gap = float(np.abs(ds.f.values - ds.f_fd.values).max())
    assert gap < 0.01  # the paper's Fig. 12: meshfree and FD agree
    assert f"RBF-GE (gamma=0.01) with mirror ghosts stays within {gap:.2g} of FD" in text
    assert "as the paper's Fig. 12" in text and (out / "profiles.png").is_file()
