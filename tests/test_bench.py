"""``python -m sphpf.bench`` at a smoke size: the files and keys it promises (no timing is
asserted: speed is what the benchmark shows, not what a test checks)."""

import json

import pytest

from sphpf import bench
from sphpf.budget import lattice_neighbours


def test_bench_writes_every_key_per_kind_and_size(tmp_path):
    assert bench.main(["--sizes", "400", "--repeats", "1",
                       "--no-spectrum", "--no-compile", "--triad-doubles", str(1 << 20),
                       "--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "benchmark.json").read_text())
    size = report["sizes"]["400"]
    for kind in bench.GEOMETRY_KINDS["square"]:
        assert set(size[kind]) >= {"seconds_per_step", "pair_updates_per_second",
                                   "bytes_per_step", "triad_bytes_per_second",
                                   "bandwidth_fraction"}
        assert size[kind]["bytes_per_step"] > 0
    assert size["peak_bytes_per_particle"] > 0
    assert report["refusal_seconds"] > 0  # the guard's refusal timed here, in no test
    text = (tmp_path / "benchmark.md").read_text()
    assert "| pf |" in text and "refuses the disk at spacing 1e-6" in text


def test_bench_in_the_cube_measures_the_matrix_and_fd_steps(tmp_path):
    """``--geometry box --kinds matrix,fd``: 3D rows of the cube's lattice (about 1000
    particles, 10 per side) and the 3D FD step on as many cells; the particle phase-field
    kinds are refused in 3D."""
    assert bench.main(["--geometry", "box", "--sizes", "1000", "--repeats", "1",
                       "--kinds", "matrix,fd",
                       "--no-spectrum", "--no-compile", "--triad-doubles", str(1 << 20),
                       "--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "benchmark.json").read_text())
    size = report["sizes"]["1000"]
    assert size["particles"] == 10**3 and size["fd"]["size"] == 10**3
    # mirror ghosts complete every particle's support: each holds the lattice points strictly
    # inside MLS-S4's radius (2.5 spacings), counted by brute force
    assert size["neighbours_per_particle"] == lattice_neighbours(
        bench.FAMILIES["mls_s4"].default_h, 3) == 81
    # the matrix step moves at least the folded Laplacian once and T three times
    assert size["matrix"]["bytes_per_step"] > 3 * 8 * size["particles"]
    assert "unit cube" in (tmp_path / "benchmark.md").read_text()
    try:
        bench.main(["--geometry", "box", "--kinds", "pf", "--out", str(tmp_path)])
    except SystemExit as refusal:
        assert refusal.code == 2  # argparse's usage error, naming the allowed kinds
    else:
        raise AssertionError("--kinds pf was not refused in the cube")


@pytest.mark.slow
def test_bench_measures_the_bands_beside_each_other(tmp_path):
    """``--kinds band,band2d`` in the cube: the 3D band's Karma-Rappel step (the 5 W0 seed in
    the 16 W0 octant) and the 2D band's, each with its node updates, bytes and fraction."""
    assert bench.main(["--geometry", "box", "--sizes", "1000", "--repeats", "1",
                       "--kinds", "band,band2d", "--no-spectrum", "--no-compile",
                       "--triad-doubles", str(1 << 20), "--out", str(tmp_path)]) == 0
    size = json.loads((tmp_path / "benchmark.json").read_text())["sizes"]["1000"]
    assert size["band"]["stencil"] == 81 and size["band2d"]["stencil"] == 21
    for kind in ("band", "band2d"):
        assert size[kind]["node_updates_per_second"] > 0 and size[kind]["bytes_per_step"] > 0
        assert 0 < size[kind]["bandwidth_fraction"]
    assert "| band |" in (tmp_path / "benchmark.md").read_text()
