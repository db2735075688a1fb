"""The documentation site (``docs/``): it builds with warnings as errors, its configuration
reference lists every key a run takes, and the README keeps its quick start and stays short.
"""

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import composed

ROOT = Path(__file__).parents[1]
README = (ROOT / "README.md").read_text()
QUICK_START = ("apt-get update && apt-get install -y libglu1-mesa libgl1 libxcursor1 libxft2 "
               "libxinerama1 libfontconfig1 libx11-6 python3-venv && python3 -m venv .venv && "
               ".venv/bin/pip install -e . && .venv/bin/python -m sphpf.run")


def reference_module():
    spec = importlib.util.spec_from_file_location(
        "config_reference", ROOT / "docs" / "_ext" / "config_reference.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclass resolves annotations through it
    spec.loader.exec_module(module)
    return module


def composed_keys(*overrides) -> set[str]:
    """The dotted keys of ``python -m sphpf.run <overrides>``'s config, lists as leaves."""
    import dataclasses

    def walk(tree, prefix):
        if dataclasses.is_dataclass(tree):
            tree = {f.name: getattr(tree, f.name) for f in dataclasses.fields(tree)}
        if isinstance(tree, dict):
            for key, value in tree.items():
                yield from walk(value, f"{prefix}.{key}" if prefix else key)
        else:
            yield prefix

    return set(walk(composed(*overrides, base=()), ""))


@pytest.fixture(scope="module")
def reference_text():
    return reference_module().reference()


def sections(text: str) -> dict[str, set[str]]:
    """``{section title: {keys of its table's rows}}`` of the generated page."""
    found, title = {}, None
    for line in text.splitlines():
        heading = re.match(r"## `?([^`]+)`?$", line)
        if heading:
            title = heading.group(1)
            found[title] = set()
        row = re.match(r"\| `([\w.]+)` \|", line)
        if row and title:
            found[title].add(row.group(1))
    return found


def test_every_composed_key_of_every_scene_is_in_the_reference(reference_text):
    """Every key of each scene's bare default config (Hydra composing conf/ over the
    schemas) has a row: under its scene for ``scene.*``, under its geometry or model schema
    for those groups, under its group otherwise."""
    from sphpf.scenes import SCENES

    tables = sections(reference_text)
    for scene in SCENES:
        config = composed(f"scene={scene}", base=())
        for key in composed_keys(f"scene={scene}"):
            group = key.split(".")[0] if "." in key else None
            if group in ("scene", "geometry", "model"):
                title = f"{group}={getattr(config, group).name}"
            else:
                title = group or "Top-level keys"
            key = re.sub(r"\.\d+$", "", key)  # a list's items are its key's
            assert key in tables.get(title, ()), (scene, title, key)


def test_a_key_missing_from_a_schema_row_is_caught(reference_text):
    """The check above fails when a row is dropped (the reference without kernel.h)."""
    dropped = "\n".join(line for line in reference_text.splitlines()
                        if not line.startswith("| `kernel.h` |"))
    assert "kernel.h" in sections(reference_text)["kernel"]
    assert "kernel.h" not in sections(dropped)["kernel"]


def test_reference_rows_state_type_default_range_and_readers(reference_text):
    """A few rows against what the code says: kernel.h is a float of default 2.5 checked
    to be > 0 and >= 1 spacing, read by every scene that builds interpolants;
    scene=pfhub_bm3's bare default picks MLS-S4; scene.half_width is read by peaks alone."""
    rows = {re.match(r"\| `([\w.]+)` \|", line).group(1) + "@" + str(i): line
            for i, line in enumerate(reference_text.splitlines())
            if re.match(r"\| `([\w.]+)` \|", line)}
    kernel_h = next(line for key, line in rows.items() if key.startswith("kernel.h@"))
    cells = [cell.strip() for cell in kernel_h.strip("|").split(" | ")]
    assert cells[2:4] == ["`float`", "`2.5`"]
    assert "a finite number > 0" in cells[4] and "at least 1 particle spacing" in cells[4]
    assert set(cells[6].split(", ")) == {"diffusion_1d", "heat", "kr_steady_tip",
                                         "multi_seed", "peaks", "pfhub_bm3", "planar", "seed"}
    family = next(line for key, line in rows.items() if key.startswith("kernel.family@"))
    assert "scene=pfhub_bm3: `mls_s4`" in family
    half_width = next(line for key, line in rows.items()
                      if key.startswith("scene.half_width@"))
    assert half_width.strip("|").split(" | ")[6].strip() == "peaks"


def test_site_builds_with_warnings_as_errors(tmp_path):
    """``sphinx-build -W -b html docs``: no warning; the reference page lists the keys and
    every study has its page with its committed report's figures."""
    out = tmp_path / "html"
    result = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "-q", "-b", "html", "-d",
         str(tmp_path / "doctrees"), str(ROOT / "docs"), str(out)],
        capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-3000:]
    page = (out / "_generated" / "configuration.html").read_text()
    for key in ("kernel.h", "narrow_band.spacing", "scene.velocity_window", "model.eps4",
                "geometry.hole_radius", "cache.dir"):
        assert f"{key}</span>" in page, key
    for study in sorted(p.stem for p in (ROOT / "experiments").glob("*.yaml")):
        html = (out / "_generated" / "studies" / f"{study}.html").read_text()
        reports = sorted((ROOT / "reports" / "results" / study).glob("*.md"))
        figures = re.findall(r"!\[[^]]*\]\(([^)]+\.png)\)",
                             "".join(r.read_text() for r in reports))
        shown = re.findall(r'<img[^>]+src="[./]*_images/([^"]+)"', html)
        assert len(shown) == len(figures), (study, figures, shown)
        for figure in figures:  # Sphinx numbers a name it has seen: fields.png, fields1.png
            stem = Path(figure).stem
            assert any(re.fullmatch(rf"{re.escape(stem)}\d*\.png", s) for s in shown), figure
        assert (not reports) == ("No report of this study is committed" in html), study
    assert (out / "index.html").is_file()


def test_readme_keeps_its_quick_start_and_stays_short():
    assert len(README.splitlines()) <= 150
    blocks = re.findall(r"```bash\n(.*?)\n```", README, re.S)
    assert blocks[0] == QUICK_START
    assert blocks[1] == QUICK_START.replace(
        "python3-venv &&", "python3-venv slurm-wlm munge &&").replace(
        "pip install -e . && .venv/bin/python -m sphpf.run",
        "pip install -e '.[test]' && .venv/bin/python -m pytest -n 2")
    assert "docs/_build/html/index.html" in README


def test_ci_runs_the_readmes_test_command_verbatim():
    blocks = re.findall(r"```bash\n(.*?)\n```", README, re.S)
    assert blocks[1] in (ROOT / ".ci" / "run").read_text().splitlines()
