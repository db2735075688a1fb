"""The import rule of ARCHITECTURE.md, read from the code: every import in ``sphpf/`` goes to a
lower layer or stays in its own unit, and the module graph has no circle."""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "sphpf"


def layer_table() -> dict[str, int]:
    """unit -> layer number, from the table of ARCHITECTURE.md."""
    layers = {}
    for line in (ROOT / "ARCHITECTURE.md").read_text().splitlines():
        match = re.match(r"\|\s*(\d+)\s*\|([^|]+)\|", line)
        if match:
            for unit in re.findall(r"`([\w.]+)`", match.group(2)):
                layers[unit] = int(match.group(1))
    return layers


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict[str, Path]:
    return {module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


def resolve(name: str, known: dict[str, Path]) -> str:
    """The longest known module that ``name`` is or lies in."""
    while name not in known and "." in name:
        name = name.rsplit(".", 1)[0]
    return name


def imports(module: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The sphpf modules that ``module`` imports anywhere in its code."""
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            # `from sphpf.geometry import shapes` imports the submodule shapes
            names = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base
                     for alias in node.names]
        else:
            continue
        found.update(resolve(name, known) for name in names if name.split(".")[0] == "sphpf")
    found.discard(module)
    return found


def unit(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "sphpf"


def graph() -> dict[str, set[str]]:
    known = modules()
    return {module: imports(module, path, known) for module, path in known.items()}


def test_the_table_lists_every_unit_once():
    layers = layer_table()
    units = {unit(module) for module in modules()}
    assert units <= set(layers), f"modules in no layer of ARCHITECTURE.md: {units - set(layers)}"
    assert set(layers) <= units, f"layers name units that do not exist: {set(layers) - units}"


def test_every_import_goes_down_or_stays_in_its_unit():
    layers = layer_table()
    upward = [f"{importer} (layer {layers[unit(importer)]}) imports {target} "
              f"(layer {layers[unit(target)]})"
              for importer, targets in graph().items() for target in targets
              if unit(importer) != unit(target)
              and not layers[unit(importer)] < layers[unit(target)]]
    assert not upward, "\n".join(upward)


def test_no_import_circle():
    edges = graph()
    state: dict[str, int] = {}  # 1: on the current path, 2: done

    def visit(module: str, path: list[str]) -> None:
        state[module] = 1
        for target in sorted(edges[module]):
            if state.get(target) == 1:
                circle = path[path.index(target):] + [target]
                pytest.fail("import circle: " + " -> ".join(circle))
            if target not in state:
                visit(target, path + [target])
        state[module] = 2

    for module in sorted(edges):
        if module not in state:
            visit(module, [module])


def test_numerics_never_import_figures():
    """Only scenes (and what is above them) reach sphpf.plots; nothing draws with pyplot."""
    allowed = {"plots", "scenes", "runner", "run", "report"}
    offenders = [module for module, targets in graph().items()
                 if unit(module) not in allowed and any(unit(t) == "plots" for t in targets)]
    assert not offenders, offenders
    drawing = [module for module, path in modules().items()
               if unit(module) != "plots" and "matplotlib.figure" in path.read_text()]
    assert not drawing, f"figures drawn outside sphpf.plots: {drawing}"


def test_report_scripts_read_result_files_only():
    """STYLE: report scripts never import the solver (only sphpf.report and sphpf.io)."""
    for script in sorted((ROOT / "reports").glob("*.py")):
        for node in ast.walk(ast.parse(script.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("sphpf"):
                assert node.module in ("sphpf.report", "sphpf.io"), f"{script.name}: {node.module}"
            if isinstance(node, ast.Import):
                for alias in node.names:
                    assert not alias.name.startswith("sphpf") or alias.name in (
                        "sphpf.report", "sphpf.io"), f"{script.name}: {alias.name}"


def test_the_rule_catches_an_upward_import(tmp_path):
    """The checker itself: an upward import and a circle in a made-up package are found."""
    known = {"sphpf.io": tmp_path / "io.py", "sphpf.runner": tmp_path / "runner.py"}
    known["sphpf.io"].write_text("from sphpf.runner import run\n")
    known["sphpf.runner"].write_text("from sphpf import io\n")
    assert imports("sphpf.io", known["sphpf.io"], known) == {"sphpf.runner"}
    assert imports("sphpf.runner", known["sphpf.runner"], known) == {"sphpf.io"}
    layers = layer_table()
    assert layers["io"] > layers["runner"]  # io -> runner goes up: the rule forbids it
