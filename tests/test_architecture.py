"""The import rule of ARCHITECTURE.md, read from the code: every import in ``sphpf/`` goes to a
lower layer or stays in its own unit, and the module graph has no circle."""

import ast
import re
from pathlib import Path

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


def upward_imports(edges: dict[str, set[str]], layers: dict[str, int]) -> list[str]:
    """The imports of ``edges`` that break the rule: to another unit not in a lower layer."""
    return [f"{importer} (layer {layers[unit(importer)]}) imports {target} "
            f"(layer {layers[unit(target)]})"
            for importer, targets in sorted(edges.items()) for target in sorted(targets)
            if unit(importer) != unit(target)
            and not layers[unit(importer)] < layers[unit(target)]]


def import_circle(edges: dict[str, set[str]]) -> list[str] | None:
    """One circle of ``edges`` (its modules, the first repeated at the end), or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done

    def visit(module: str, path: list[str]) -> list[str] | None:
        state[module] = 1
        for target in sorted(edges.get(module, ())):
            if state.get(target) == 1:
                return path[path.index(target):] + [target]
            if target not in state:
                found = visit(target, path + [target])
                if found:
                    return found
        state[module] = 2
        return None

    for module in sorted(edges):
        if module not in state:
            found = visit(module, [module])
            if found:
                return found
    return None


def test_every_import_goes_down_or_stays_in_its_unit():
    upward = upward_imports(graph(), layer_table())
    assert not upward, "\n".join(upward)


def test_no_import_circle():
    circle = import_circle(graph())
    assert circle is None, "import circle: " + " -> ".join(circle)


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
    """The checker itself, run on a made-up package: an upward import and a circle are
    found by the same functions the two tests above run on sphpf, and a package that keeps
    the rule passes them."""
    known = {"sphpf.io": tmp_path / "io.py", "sphpf.runner": tmp_path / "runner.py",
             "sphpf.config": tmp_path / "config.py"}
    known["sphpf.io"].write_text("from sphpf.runner import run\n")
    known["sphpf.runner"].write_text("from sphpf import io\nimport sphpf.config\n")
    known["sphpf.config"].write_text("import numpy\n")
    edges = {module: imports(module, path, known) for module, path in known.items()}
    assert edges == {"sphpf.io": {"sphpf.runner"}, "sphpf.runner": {"sphpf.io", "sphpf.config"},
                     "sphpf.config": set()}
    layers = layer_table()
    assert layers["io"] > layers["config"] > layers["runner"]  # io -> runner goes up
    assert upward_imports(edges, layers) == [
        f"sphpf.io (layer {layers['io']}) imports sphpf.runner (layer {layers['runner']})"]
    assert import_circle(edges) == ["sphpf.io", "sphpf.runner", "sphpf.io"]
    # without the upward import: no break of the rule and no circle
    known["sphpf.io"].write_text("import numpy\n")
    edges = {module: imports(module, path, known) for module, path in known.items()}
    assert upward_imports(edges, layers) == [] and import_circle(edges) is None
