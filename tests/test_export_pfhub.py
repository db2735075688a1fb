"""``python -m sphpf.export RUN_DIR --pfhub``: PFHub benchmark 3's upload files, read back."""

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import composed

from sphpf import export
from sphpf.io import load
from sphpf.runner import run


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("bm3")
    run(composed("scene=pfhub_bm3", "+method=fd9", "geometry.length=24",
                 "particles.spacing=0.8", "t_end=10", "output.every=50"), out)
    return out


def test_pfhub_files_read_back(run_dir, capsys):
    assert export.main([str(run_dir), "--pfhub"]) == 0
    out = run_dir / "pfhub"
    printed = capsys.readouterr().out.split()
    with load(run_dir / "result.nc") as ds:
        t_end = float(ds.t[-1])
        series = {name: ds[name].values for name in ("free_energy", "solid_area", "tip_phi05",
                                                     "tip_phi0")}
        time, attrs = ds.t.values, dict(ds.attrs)
        contour = np.column_stack([ds.contour_x.values, ds.contour_y.values])
    contour_name = f"phase_field_{t_end:g}".replace(".", "_")
    expected = {"free_energy.csv", "solid_fraction.csv", "tip_position.csv",
                f"{contour_name}.csv", "meta.yaml"}
    assert {p.name for p in out.iterdir()} == expected
    assert sorted(printed) == sorted(str(out / name) for name in expected)
    # PFHub's column names, our values
    energy = pd.read_csv(out / "free_energy.csv")
    assert list(energy.columns) == ["time", "free_energy"]
    assert np.allclose(energy.time, time) and np.allclose(energy.free_energy,
                                                          series["free_energy"])
    solid = pd.read_csv(out / "solid_fraction.csv")
    assert list(solid.columns) == ["time", "solid_fraction"]
    assert np.allclose(solid.solid_fraction, series["solid_area"])  # PFHub: int (phi+1)/2
    tip = pd.read_csv(out / "tip_position.csv")
    assert list(tip.columns) == ["time", "tip_position", "tip_position_phi0"]
    assert np.allclose(tip.tip_position, series["tip_phi05"])
    assert np.allclose(tip.tip_position_phi0, series["tip_phi0"])
    line = pd.read_csv(out / f"{contour_name}.csv")
    assert list(line.columns) == ["x", "y"] and len(line) > 10
    assert not line.isna().any().any()
    assert np.allclose(line.to_numpy(), contour[: len(line)])  # the longest line comes first
    meta = yaml.safe_load((out / "meta.yaml").read_text())
    assert meta["benchmark"] == {"id": "3a", "version": "1"}
    hardware = meta["metadata"]["hardware"]
    assert hardware["cores"] == str(attrs["numba_threads"]) and hardware["nodes"] == "1"
    data = {entry["name"]: entry for entry in meta["data"]}
    assert float(data["run_time"]["values"][0]["wall_time"]) == pytest.approx(
        attrs["wall_seconds"], rel=1e-5)
    assert float(data["run_time"]["values"][0]["sim_time"]) == pytest.approx(t_end, rel=1e-5)
    memory = data["memory_usage"]["values"][0]
    assert memory["unit"] == "KB" and int(memory["value"]) == attrs["peak_memory_kb"] > 0
    for name in ("free_energy", "solid_fraction", "tip_position", contour_name):
        assert (out / data[name]["url"]).is_file()
        assert set(data[name]["format"]["parse"]) <= set(pd.read_csv(out / data[name]["url"]))


def test_pfhub_export_refuses_another_scene(tmp_path):
    run(composed("scene=heat", "geometry.length=1", "particles.spacing=0.1", "kernel=mls_s4",
                 "t_end=0.001"), tmp_path)
    assert export.main([str(tmp_path), "--pfhub"]) == 2


def test_pfhub_meta_of_a_band_run_names_both_spacings(tmp_path):
    # the interface's resolution is the band's: a summary with the heat spacing alone misleads
    run(composed("scene=pfhub_bm3", "kernel=mls_s4", "geometry.length=24", "t_end=2",
                 "particles.spacing=1.6", "narrow_band=on", "narrow_band.spacing=0.8",
                 "output.every=50"), tmp_path)
    assert export.main([str(tmp_path), "--pfhub"]) == 0
    summary = yaml.safe_load((tmp_path / "pfhub" / "meta.yaml").read_text())["metadata"][
        "summary"]
    assert "band spacing 0.8, heat particles spacing 1.6" in summary
