"""Report pfhub_bm3 (PFHub benchmark 3a against the published submissions): the stored
submissions' series parse, each in increasing time, thinned and credited; the report is built
from a reduced run of the experiment and states its comparison with the numbers of the files."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import composed, report_module

import sphpf.run as entry
from sphpf.io import load
from sphpf.runner import run

ROOT = Path(entry.CONF_DIR).parent
DATA = ROOT / "reports" / "data" / "pfhub_bm3"
# each stored quantity and the way it goes in time: the tip advances, the solid grows, the
# free energy falls (a digit mistyped in a copy would show as a step against it)
DIRECTIONS = {"tip_position": 1, "solid_fraction": 1, "free_energy": -1}


@pytest.mark.parametrize("quantity", DIRECTIONS)
def test_stored_submissions_parse_in_increasing_time(quantity):
    table = pd.read_csv(DATA / f"{quantity}.csv")
    assert list(table.columns) == ["submission", "t", "value"]
    assert np.isfinite(table[["t", "value"]].to_numpy(dtype=float)).all()
    readme = (DATA / "README.md").read_text()
    assert table["submission"].nunique() >= 3
    for name, group in table.groupby("submission", sort=False):
        t, value = group["t"].to_numpy(), group["value"].to_numpy()
        assert np.all(np.diff(t) > 0), name  # the file's order is time's
        assert np.all(DIRECTIONS[quantity] * np.diff(value) > 0), name
        assert 2 <= len(t) <= 200, name  # thinned to draw curves, no more
        assert t[-1] >= 1500.0, name  # every series reaches the benchmark's end
        assert f"| {name} |" in readme, name  # its source is named


def test_report_compares_a_reduced_run_with_the_submissions(tmp_path):
    """One job of the experiment on the 48 W0 box to t = 20 (a few seconds), compared at
    t = 10 and 20: the tip sentence carries the run's tip and the submissions' range and
    median computed here from the stored file."""
    sweep = tmp_path / "sweep"
    config = composed("+experiment=pfhub_bm3", "narrow_band.spacing=0.8", "geometry.length=48",
                      "t_end=20", base=())
    path = run(config, sweep / "0")
    report_module("pfhub_bm3").main([str(sweep)], times=(10.0, 20.0))
    text = (sweep / "report.md").read_text()
    assert all((sweep / f"{name}.png").is_file() for name in DIRECTIONS)
    assert "| band 0.8 / heat 2.4, U on band, isotropic |" in text
    assert "are not the benchmark" in text
    with load(path) as ds:
        tip = float(np.interp(20.0, ds.t.values, ds.tip_phi05.values))
    table = pd.read_csv(DATA / "tip_position.csv")
    # every stored tip series starts by t = 0.1, so each has a value at t = 20
    others = [float(np.interp(20.0, g["t"], g["value"])) for _, g in table.groupby("submission")]
    assert f"At t = 20 our tip is {tip:.1f} (band 0.8 / heat 2.4, U on band, isotropic, " in text
    assert (f"the {len(others)} submissions span {min(others):.1f} to {max(others):.1f} "
            f"(median {np.median(others):.1f})") in text


def test_convergence_sentence_gives_the_two_finest_band_spacings_change(tmp_path):
    """Three reduced runs (band 0.8 and 0.6, and 0.8 at half the time step): the report's
    convergence table pairs the runs that differ in one key only, and its sentence gives the
    two finest band spacings' tip and area changes as computed here from their files."""
    sweep = tmp_path / "sweep"
    reduced = ("geometry.length=48", "t_end=20")
    paths = {name: run(composed("+experiment=pfhub_bm3", *reduced, *extra, base=()),
                       sweep / name)
             for name, extra in {"coarse": ("narrow_band.spacing=0.8",),
                                 "fine": ("narrow_band.spacing=0.6",),
                                 "half_dt": ("narrow_band.spacing=0.8",
                                             "scene.dt_safety=0.45")}.items()}
    report_module("pfhub_bm3").main([str(sweep)], times=(10.0, 20.0))
    text = (sweep / "report.md").read_text()

    def final(name, variable):
        with load(paths[name]) as ds:
            return float(np.interp(20.0, ds.t.values, ds[variable].values))

    tip, area = (100 * (final("fine", v) / final("coarse", v) - 1)
                 for v in ("tip_phi05", "solid_area"))
    assert (f"The two finest band spacings (0.8 and 0.6 W0, band 0.8 / heat 2.4, U on band, "
            f"isotropic refined) differ by {tip:+.2f} % in tip and {area:+.2f} % in solid "
            f"area at t = 20") in text
    assert "| band 0.8 / heat 2.4, U on band, isotropic, dt x0.45 |" in text
    # the time-step pair is in the table: refined "dt x" from 0.9 to 0.45
    assert any(line.startswith("| dt x ") and "0.9 " in line and "0.45" in line
               for line in text.splitlines())
