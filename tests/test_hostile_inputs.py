"""A campaign of hostile inputs through the real CLI (``python -m sphpf.run``), across every
config group: each must exit 2 with exactly one line ``sphpf: error: ...`` naming the key, no
traceback, no result file, and nothing written outside the run directory.

Every row runs in the default suite: the whole campaign goes through the CLI's entry
(``sphpf.run.cli``, what ``python -m sphpf.run`` calls) in one Python process, each row
with its own argv, working directory and captured output (one process, ~12 s for all the
rows, instead of one process a row, ~1.5-5 s each); the first row of each group and every
``_target_`` injection row also run as a process of their own, ``python -m sphpf.run``
exactly as a user types it."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

ROWS = [
    # (group, overrides, the key the message must name)
    ("kernel", ["kernel=nope"], "kernel"),
    ("kernel", ["kernel.bogus=1"], "kernel.bogus"),
    ("kernel", ["kernel.h=abc"], "kernel.h"),
    ("kernel", ["kernel.h=0.5"], "kernel.h"),
    ("kernel", ["kernel=mls_s4", "kernel.h=1.2"], "kernel.h"),
    ("kernel", ["kernel.degree=7"], "kernel.degree"),
    ("kernel", ["kernel.laplacian=fancy"], "kernel.laplacian"),
    ("kernel", ["kernel.max_spread=0.5"], "kernel.max_spread"),
    ("kernel", ["kernel.max_condition=nan"], "kernel.max_condition"),
    ("kernel", ["kernel=rbf_phs", "kernel.power=4"], "kernel.power"),  # odd powers only
    ("kernel", ["kernel=rbf_phs", "kernel.power=9"], "kernel.power"),
    ("kernel", ["kernel=rbf_phs", "kernel.degree=1"], "kernel.degree"),  # 2-4
    ("kernel", ["kernel=rbf_phs", "kernel.degree=5"], "kernel.degree"),
    ("kernel", ["kernel=rbf_phs", "kernel.power=7", "kernel.degree=2"], "kernel.degree"),
    ("kernel", ["kernel=rbf_phs", "kernel.degree=4"], "kernel.h"),  # 30 points, 25 inside 3
    ("top", ["gamma=-1"], "gamma"),
    ("top", ["gamma=inf"], "gamma"),
    ("top", ["gamma=[1,2]"], "gamma"),
    ("top", ["dt=-0.001"], "dt"),
    ("top", ["dt=fast"], "dt"),
    ("top", ["steps=1.5"], "steps"),
    ("top", ["steps=-3"], "steps"),
    ("top", ["t_end=0"], "t_end"),
    ("top", ["resume=maybe"], "resume"),
    ("top", ["foo=1"], "foo"),
    ("top", ["gamma=[1,"], "gamma"),
    ("particles", ["particles.spacing=1e-6"], "particles.spacing"),
    ("particles", ["particles.spacing=-0.1"], "particles.spacing"),
    ("particles", ["particles.spacing=abc"], "particles.spacing"),
    ("particles", ["particles=lattice", "particles.jitter=0.7"], "particles.jitter"),
    ("particles", ["particles.jitter=null"], "particles.jitter"),
    ("particles", ["particles=hexagonal"], "particles"),
    ("particles", ["particles=lattice", "particles.structured=true"], "particles.structured"),
    ("particles", ["scene=peaks", "particles=lattice", "particles.n=1000000"], "particles.n"),
    ("geometry", ["geometry=triangle"], "geometry"),
    ("geometry", ["geometry.radius=-1"], "geometry.radius"),
    ("geometry", ["geometry=square_with_hole", "geometry.hole_radius=4"],
     "geometry.hole_radius"),
    ("geometry", ["geometry.centre=[nan,3]"], "geometry.centre"),
    ("geometry", ["geometry.centre=[[1,2],[3,4]]"], "geometry.centre"),
    ("geometry", ["geometry=square", "particles=lattice", "geometry.length=0.1"],
     "scene.radius"),  # each valid alone: the default seed fills the small square
    ("model", ["model=karma"], "model"),
    ("model", ["model.tau=0"], "model.tau"),
    ("model", ["model.delta=nan"], "model.delta"),
    ("model", ["model.mode=four"], "model.mode"),
    ("scene", ["scene=volcano"], "scene"),
    ("scene", ["scene.radius=100"], "scene.radius"),
    ("scene", ["scene.centre=[50,50]"], "scene.centre"),
    ("scene", ["scene.radius=-0.1"], "scene.radius"),
    ("scene", ["scene.dt_safety=2"], "scene.dt_safety"),
    ("scene", ["scene=multi_seed", "scene.count=0"], "scene.count"),
    ("scene", ["scene=multi_seed", "scene.centres=[[1,2,3]]"], "scene.centres"),
    ("scene", ["scene=planar", "geometry=square", "particles=lattice", "scene.height=7"],
     "scene.height"),
    ("solver", ["solver=fd"], "solver"),
    ("solver", ["solver=fd", "geometry=square", "particles=lattice", "solver.laplacian=7"],
     "solver.laplacian"),
    ("solver", ["solver=spectral"], "solver"),
    ("solver", ["solver.bulk_tolerance=0.5"], "solver.bulk_tolerance"),
    ("output", ["output.every=0"], "output.every"),
    ("output", ["output.checkpoint_every=-5"], "output.checkpoint_every"),
    ("output", ["output.snapshots=abc"], "output.snapshots"),
    ("boundary", ["boundary.ghosts=teleport"], "boundary.ghosts"),
    ("boundary", ["boundary.mirror_h=-1"], "boundary.mirror_h"),
    ("plot", ["+plot=nothing"], "plot"),
    ("instantiate", ["+kernel._target_=os.system"], "kernel._target_"),
    ("instantiate", ["+hydra.callbacks.x._target_=os.system"], "hydra.callbacks.x._target_"),
]
FIRST = {}
for _index, (_group, _, _) in enumerate(ROWS):
    FIRST.setdefault(_group, _index)

# Each row through sphpf.run.cli in this one process: argv, the working directory and
# stdout / stderr are the row's own; the exit code is SystemExit's.
CAMPAIGN_SCRIPT = """
import contextlib, io, json, os, sys, traceback
import sphpf.run as entry
results = []
for overrides, directory in json.loads(sys.argv[1]):
    os.chdir(directory)
    os.environ.pop("HYDRA_FULL_ERROR", None)
    sys.argv = [entry.__file__, *overrides, "hydra.run.dir=" + os.path.join(directory, "run")]
    err, out, code = io.StringIO(), io.StringIO(), 0
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            entry.cli()
        except SystemExit as stop:
            code = stop.code if isinstance(stop.code, int) else 1
        except BaseException:
            traceback.print_exc()
            code = None
    results.append({"returncode": code, "stderr": err.getvalue(), "stdout": out.getvalue()})
print(json.dumps(results))
"""


def environment():
    env = dict(os.environ, PYTHONPATH=str(ROOT))  # the checkout's sphpf
    env.pop("HYDRA_FULL_ERROR", None)
    return env


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """Every row's outcome and its working directory, from one process."""
    directories = [tmp_path_factory.mktemp(f"row{index}") for index in range(len(ROWS))]
    rows = [[overrides, str(directory)]
            for (_, overrides, _), directory in zip(ROWS, directories, strict=True)]
    done = subprocess.run([sys.executable, "-c", CAMPAIGN_SCRIPT, json.dumps(rows)],
                          cwd=tmp_path_factory.getbasetemp(), env=environment(),
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    results = json.loads(done.stdout.strip().splitlines()[-1])
    return {tuple(overrides): (subprocess.CompletedProcess(overrides, **result), directory)
            for (_, overrides, _), result, directory in zip(ROWS, results, directories,
                                                            strict=True)}


def assert_refused(result, key, directory):
    """Exit 2, one line naming the key, no traceback, nothing written but the run dir."""
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, result.stderr
    assert len(lines) == 1 and lines[0].startswith("sphpf: error: "), result.stderr
    assert key in lines[0]
    assert "Traceback" not in result.stderr + result.stdout
    assert not list(directory.rglob("result.nc")) and not list(directory.rglob("*.png"))
    outside = [p for p in directory.iterdir() if p.name != "run"]
    assert not outside, f"written outside the run directory: {outside}"
    return lines[0]


def row_ids():
    return [" ".join(overrides) for _, overrides, _ in ROWS]


def test_the_campaign_has_at_least_40_distinct_inputs_across_every_group():
    assert len({tuple(o) for _, o, _ in ROWS}) == len(ROWS) >= 40
    assert {g for g, _, _ in ROWS} >= {"kernel", "particles", "geometry", "model", "scene",
                                       "solver", "output", "boundary", "plot", "top",
                                       "instantiate"}


@pytest.mark.parametrize("overrides,key", [(o, k) for _, o, k in ROWS], ids=row_ids())
def test_hostile_input_exits_2_with_one_line_naming_the_key(overrides, key, campaign):
    result, directory = campaign[tuple(overrides)]
    line = assert_refused(result, key, directory)
    if "_target_" in key:  # refused by sphpf's guard, before Hydra reads the override
        assert "sphpf instantiates nothing from user input" in line
    print(f"| `{' '.join(overrides)}` | {result.returncode} | {line} |")


@pytest.mark.parametrize("overrides,key", [
    pytest.param(o, k, id=" ".join(o)) for index, (group, o, k) in enumerate(ROWS)
    if FIRST[group] == index or group == "instantiate"])
def test_the_cli_process_refuses_each_group_and_every_injection(overrides, key, tmp_path):
    """``python -m sphpf.run`` as a process of its own: the first row of each group and
    every ``_target_`` row (Hydra must never get to instantiate one)."""
    result = subprocess.run([sys.executable, "-m", "sphpf.run", *overrides,
                             "hydra.run.dir=" + str(tmp_path / "run")], cwd=tmp_path,
                            env=environment(), capture_output=True, text=True, timeout=120)
    line = assert_refused(result, key, tmp_path)
    if "_target_" in key:  # refused by sphpf's guard, before Hydra reads the override
        assert "sphpf instantiates nothing from user input" in line
