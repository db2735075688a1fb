"""An exported run opens in a real reader: meshio reads the VTU files back with the result
file's fields on its nodes; the CSV series equal the result's."""

import meshio
import numpy as np
import pandas as pd
import pytest
from conftest import composed

from sphpf.export import export, main
from sphpf.io import load
from sphpf.runner import run

SMALL = ["geometry=square_with_hole", "geometry.length=1.6", "geometry.hole_radius=0.2",
         "particles.spacing=0.05", "t_end=0.02", "output.every=20", "output.plot=false",
         "kernel=mls_s4"]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    run(composed("scene=multi_seed", "scene.count=2", "scene.min_gap=0.2", "scene.radius=0.08",
                 *SMALL), out)
    return out


def test_vtu_snapshots_carry_the_result_fields(run_dir):
    written = export(run_dir)
    ds = load(run_dir / "result.nc")
    vtus = sorted(p for p in written if p.suffix == ".vtu")
    assert len(vtus) == ds.sizes["snapshot"]
    for k, path in enumerate(vtus):
        mesh = meshio.read(path)
        assert np.array_equal(mesh.points[:, :2], np.column_stack([ds.x.values, ds.y.values]))
        assert np.array_equal(mesh.point_data["psi"], ds.psi.values[k])
        assert np.array_equal(mesh.point_data["T"], ds.T.values[k])
    triangles = meshio.read(vtus[-1]).cells_dict["triangle"]
    centroids = mesh.points[triangles, :2].mean(axis=1)
    # no triangle bridges the hole of radius 0.2 at the centre (0.8, 0.8)
    assert np.hypot(*(centroids - 0.8).T).min() > 0.2
    pvd = (run_dir / "export" / "snapshots.pvd").read_text()
    assert pvd.count("<DataSet ") == len(vtus)


def test_csv_series_equal_the_result_file(run_dir, capsys):
    assert main([str(run_dir), "--out", str(run_dir / "csv")]) == 0
    ds = load(run_dir / "result.nc")
    table = pd.read_csv(run_dir / "csv" / "timeseries.csv")
    assert np.allclose(table["time"], ds.t.values, rtol=1e-15, atol=0)
    assert np.allclose(table["solid_fraction"], ds.solid_fraction.values, rtol=1e-15, atol=0)
    pfhub = pd.read_csv(run_dir / "csv" / "solid_fraction.csv")
    assert list(pfhub.columns) == ["time", "solid_fraction"]
    assert "snapshots.pvd" in capsys.readouterr().out


def test_a_directory_without_a_result_is_refused(tmp_path, capsys):
    assert main([str(tmp_path)]) == 2
    assert "no result file" in capsys.readouterr().err
