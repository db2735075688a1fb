"""Sphinx extension: the configuration reference, generated from the schemas at every build.

Every key of every group comes from the dataclasses of :mod:`sphpf.config` and the scenes'
schemas (the registries :data:`sphpf.scenes.SCENES`, :data:`sphpf.config.GEOMETRY_SCHEMAS`,
:data:`sphpf.config.MODEL_SCHEMAS`), so a key added to a schema appears here without an edit.
For each key the page gives:

- its type (the schema's annotation) and its default in the default job (``python -m
  sphpf.run``), with the scenes whose bare default (``scene=<name>``) composes another value;
- what it means: the comment beside the field in the schema;
- its allowed values where the code states them: the registry it names, or the message of the
  check that refuses it (``fail("<key>", value, "<allowed>")`` or ``ConfigError("<key> = ...
  is not allowed: ...")``, read from the source);
- which scenes read it: found in the source of the modules each scene imports (the scene's
  own modules and the sphpf modules they import, the shared checks of ``sphpf.config`` aside):
  an attribute ``config.<group>.<key>``, or ``<name>.<key>`` where ``<name>`` holds
  ``config.<group>`` or is the group's own name. A model's keys are read through its parameter
  dataclass, so they are listed for the phase-field scenes that compose that model.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
import re
import sys
import tokenize
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
GENERATED = Path(__file__).resolve().parents[1] / "_generated"
PAGE_NAME = "configuration.md"

# module-level code that every run goes through, whatever its scene: its reads count for all
SHARED_MODULES = ("sphpf.runner", "sphpf.io")
# modules never searched for reads: the generic checks read every key to check it, and the
# entry points and the scene registry import every scene
NOT_SEARCHED = ("sphpf", "sphpf.config", "sphpf.run", "sphpf.scenes")
TOP_LEVEL_GROUP = ""  # gamma, seed, dt, steps, t_end, resume


def _registries() -> dict[str, list[str]]:
    """The keys whose allowed values are a registry's names."""
    from sphpf.approx import FAMILIES
    from sphpf.boundary import GHOST_MODES
    from sphpf.config import GEOMETRY_SCHEMAS, MODEL_SCHEMAS
    from sphpf.operators import LAPLACIANS
    from sphpf.particles import DISTRIBUTIONS
    from sphpf.scenes import SCENES

    return {"kernel.family": sorted(FAMILIES), "particles.distribution": sorted(DISTRIBUTIONS),
            "boundary.ghosts": list(GHOST_MODES), "kernel.laplacian": list(LAPLACIANS),
            "geometry.name": sorted(GEOMETRY_SCHEMAS), "model.name": sorted(MODEL_SCHEMAS),
            "scene.name": sorted(SCENES)}


@dataclasses.dataclass
class Key:
    """One row of the reference."""

    key: str  # dotted, e.g. kernel.h
    group: str  # kernel, scene=peaks, geometry=disk, model=kobayashi, or "" (top level)
    type: str
    default: object
    meaning: str = ""
    allowed: str = ""
    scenes: str = ""
    scene_defaults: str = ""


def field_comments(schema: type) -> dict[str, str]:
    """The comment beside each field of ``schema`` and the comment lines above it."""
    source, start = inspect.getsourcelines(schema)
    comments, above = {}, []
    tokens = tokenize.generate_tokens(iter(source).__next__)
    line_comments: dict[int, str] = {}
    for token in tokens:
        if token.type == tokenize.COMMENT:
            line_comments[token.start[0]] = token.string.lstrip("#").strip()
    for number, line in enumerate(source, start=1):
        match = re.match(r"\s+(\w+)\s*:", line)
        stripped = line.strip()
        if stripped.startswith("#"):
            above.append(line_comments.get(number, ""))
            continue
        if match and not stripped.startswith(("def ", "@")):
            text = " ".join([*above, line_comments.get(number, "")]).strip()
            comments[match.group(1)] = text
        above = []
    return comments


def _default(field: dataclasses.Field) -> object:
    if field.default is not dataclasses.MISSING:
        return field.default
    if field.default_factory is not dataclasses.MISSING:
        return field.default_factory()
    return None


def schema_keys() -> list[Key]:
    """Every key of every schema, in the order of :class:`sphpf.config.Config`."""
    from sphpf.config import GEOMETRY_SCHEMAS, MODEL_SCHEMAS, Config
    from sphpf.scenes import SCENES

    variants = {"scene": {name: scene.schema for name, scene in SCENES.items()},
                "geometry": GEOMETRY_SCHEMAS, "model": MODEL_SCHEMAS}
    keys = []
    config_comments = field_comments(Config)
    for top in dataclasses.fields(Config):
        if top.name in variants:
            for name, schema in variants[top.name].items():
                comments = field_comments(schema) if top.name != "model" else \
                    model_comments(name)
                for field in dataclasses.fields(schema):
                    keys.append(Key(f"{top.name}.{field.name}", f"{top.name}={name}",
                                    str(field.type), _default(field),
                                    comments.get(field.name, "")))
        elif dataclasses.is_dataclass(_default(top)):
            schema = type(_default(top))
            comments = field_comments(schema)
            for field in dataclasses.fields(schema):
                keys.append(Key(f"{top.name}.{field.name}", top.name, str(field.type),
                                _default(field), comments.get(field.name, "")))
        else:
            keys.append(Key(top.name, TOP_LEVEL_GROUP, str(top.type), _default(top),
                            config_comments.get(top.name, "")))
    return keys


def model_comments(name: str) -> dict[str, str]:
    """A model's keys are its parameter dataclass's fields (``sphpf.models.MODELS``)."""
    from sphpf.models import MODELS

    comments = field_comments(MODELS[name])
    comments.setdefault("name", "the model (registry sphpf.models.MODELS)")
    comments.setdefault("dt", "the model's default time step: a number or auto (the top-level "
                        "dt wins)")
    return comments


# --- allowed values, from the checks' messages -------------------------------------------


def _text(node: ast.AST, namespace: dict) -> str | None:
    """A string literal or f-string as text: each ``{expression}`` evaluated in the module's
    namespace where it names module-level things only (a registry: ``{sorted(FAMILIES)}``),
    else ``...`` (a value known only when the check runs)."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return node.value
    if isinstance(node, ast.JoinedStr):
        parts = []
        for value in node.values:
            if isinstance(value, ast.Constant):
                parts.append(str(value.value))
                continue
            try:
                parts.append(str(eval(compile(ast.Expression(value.value), "<check>", "eval"),
                                      dict(namespace))))
            except Exception:  # a local of the check: the value the user gave, a bound
                parts.append("...")
        return "".join(parts)
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add):
        left, right = _text(node.left, namespace), _text(node.right, namespace)
        return None if left is None else left + (right if right is not None else "...")
    if isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "join" and \
            isinstance(node.func.value, ast.Constant):
        try:
            return str(eval(compile(ast.Expression(node), "<check>", "eval"), dict(namespace)))
        except Exception:
            return None
    return None


@cache
def stated_ranges() -> dict[str, list[tuple[str, str]]]:
    """``{key: [(module, allowed), ...]}`` from every check in sphpf's source that names a
    key."""
    found: dict[str, list[tuple[str, str]]] = {}
    for path in sorted((ROOT / "sphpf").rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        module_name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        namespace = vars(importlib.import_module(module_name))
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if not isinstance(node, ast.Call):
                continue
            name = getattr(node.func, "id", getattr(node.func, "attr", ""))
            if name == "fail" and len(node.args) == 3:
                key, allowed = _text(node.args[0], {}), _text(node.args[2], namespace)
            elif name == "_positive" and len(node.args) == 2:
                key, allowed = _text(node.args[0], {}), "a finite number > 0"
            elif name == "ConfigError" and node.args:
                message = _text(node.args[0], namespace) or ""
                match = re.match(r"([\w.]+) = \.\.\. is not allowed: (.*)", message)
                key, allowed = (match.group(1), match.group(2)) if match else (None, None)
            else:
                continue
            if key and allowed and "..." not in key:
                found.setdefault(key, [])
                if (module_name, allowed) not in found[key]:
                    found[key].append((module_name, allowed))
    return found


# --- which scenes read a key ---------------------------------------------------------------


def _module_file(name: str) -> Path | None:
    module = sys.modules.get(name) or importlib.import_module(name)
    file = getattr(module, "__file__", None)
    return Path(file) if file else None


def _imports(name: str) -> set[str]:
    """The sphpf modules that module ``name`` imports."""
    path = _module_file(name)
    if path is None:
        return set()
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names if alias.name.startswith("sphpf")}
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("sphpf"):
            for alias in node.names:
                candidate = f"{node.module}.{alias.name}"
                try:
                    importlib.import_module(candidate)
                    found.add(candidate)
                except ImportError:
                    found.add(node.module)
    return found


@cache
def module_closure(roots: tuple[str, ...]) -> frozenset[str]:
    seen, todo = set(), list(roots)
    while todo:
        name = todo.pop()
        if name in seen or name in NOT_SEARCHED:
            continue
        seen.add(name)
        todo.extend(_imports(name))
    return frozenset(seen)


def scene_roots(scene) -> tuple[str, ...]:
    """The modules a registered scene runs: those of its schema and functions, and for a
    function of the registry itself (``sphpf.scenes``) the scene modules it calls."""
    roots = {scene.schema.__module__}
    for function in (scene.run, scene.validate, scene.plot):
        if function is None:
            continue
        module = inspect.getmodule(function)
        if module.__name__ != "sphpf.scenes":
            roots.add(module.__name__)
            continue
        for name in function.__code__.co_names:
            value = getattr(module, name, None)
            if inspect.ismodule(value) and value.__name__.startswith("sphpf"):
                roots.add(value.__name__)
    return tuple(sorted(roots))


@cache
def reads(name: str, groups: tuple[str, ...], top_level: tuple[str, ...]) -> frozenset:
    """``(group, key)`` pairs that module ``name``'s source reads (module docstring above)."""
    path = _module_file(name)
    if path is None:
        return frozenset()
    tree = ast.parse(path.read_text())
    found = set()
    for function in ast.walk(tree):
        if not isinstance(function, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Module)):
            continue
        aliases = {group: group for group in groups}
        for node in ast.walk(function):
            if isinstance(node, ast.Assign) and len(node.targets) == 1 and \
                    isinstance(node.targets[0], ast.Name) and _group_of(node.value, groups):
                aliases[node.targets[0].id] = _group_of(node.value, groups)
        for node in ast.walk(function):
            if isinstance(node, ast.Attribute):
                group = _group_of(node.value, groups) or (
                    aliases.get(node.value.id) if isinstance(node.value, ast.Name) else None)
                if group:
                    found.add((group, node.attr))
                elif isinstance(node.value, ast.Name) and node.value.id == "config" and \
                        node.attr in top_level:
                    found.add((TOP_LEVEL_GROUP, node.attr))
            elif isinstance(node, ast.Call) and getattr(node.func, "id", "") == "getattr" \
                    and len(node.args) >= 2 and isinstance(node.args[1], ast.Constant):
                target = node.args[0]
                group = _group_of(target, groups) or (
                    aliases.get(target.id) if isinstance(target, ast.Name) else None)
                if group:
                    found.add((group, node.args[1].value))
    return frozenset(found)


def _group_of(node: ast.AST, groups: tuple[str, ...]) -> str | None:
    """``config.<group>`` (or ``cfg.<group>``) as the group's name."""
    if isinstance(node, ast.Attribute) and node.attr in groups and \
            isinstance(node.value, ast.Name) and node.value.id in ("config", "cfg"):
        return node.attr
    return None


def readers(keys: list[Key]) -> dict[str, list[str]]:
    """``{dotted key: [scene, ...]}``: the scenes whose modules read the key."""
    from sphpf.scenes import SCENES

    groups = tuple(sorted({k.key.split(".")[0] for k in keys if "." in k.key}))
    top_level = tuple(k.key for k in keys if "." not in k.key)
    shared = set().union(*(reads(m, groups, top_level) for m in SHARED_MODULES))
    found: dict[str, list[str]] = {}
    for scene_name, scene in SCENES.items():
        pairs = set(shared)
        for module in module_closure(scene_roots(scene)):
            pairs |= reads(module, groups, top_level)
        for group, key in pairs:
            found.setdefault(f"{group}.{key}" if group else key, []).append(scene_name)
    return found


# --- composed defaults ---------------------------------------------------------------------


def composed(*overrides: str) -> dict:
    """The config of ``python -m sphpf.run <overrides>`` as nested dicts, interpolations
    kept as written (``${gamma}``)."""
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    import sphpf.run as entry

    with initialize_config_dir(config_dir=str(entry.CONF_DIR), version_base="1.3"):
        cfg = compose(config_name="config", overrides=list(overrides))
    return OmegaConf.to_container(cfg, resolve=False)


def flat(tree, prefix: str = "") -> dict:
    if isinstance(tree, dict):
        out = {}
        for key, value in tree.items():
            out.update(flat(value, f"{prefix}.{key}" if prefix else str(key)))
        return out
    return {prefix: tree}


def fmt(value) -> str:
    if value is None:
        return "`null`"
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    return f"`{value}`".replace("|", "\\|")


def cell(text: str) -> str:
    """Table-cell text: pipes escaped, and ``<`` outside code spans as an entity (MyST would
    take ``<name>`` for an HTML tag and drop it)."""
    parts = text.replace("|", "\\|").replace("\n", " ").split("`")
    return "`".join(part if i % 2 else part.replace("<", "&lt;") for i, part in enumerate(parts))


def option_names(group: str) -> list[str]:
    """The files of ``conf/<group>/`` a user picks (``base_*`` are the schemas)."""
    return sorted(p.stem for p in (ROOT / "conf" / group).glob("*.yaml"))


def reference() -> str:
    """The whole page, MyST Markdown."""
    from sphpf.scenes import SCENES

    keys = schema_keys()
    ranges, registries, read_by = stated_ranges(), _registries(), readers(keys)
    default_job = flat(composed())
    per_scene = {name: flat(composed(f"scene={name}")) for name in SCENES}
    per_variant = {}
    for group in ("geometry", "model"):
        for option in option_names(group):
            values = flat(composed(f"{group}={option}"))
            per_variant.setdefault((group, values[f"{group}.name"]), []).append(
                (option, values))
    for key in keys:
        allowed = []
        if key.key in registries:
            allowed.append("one of " + ", ".join(f"`{n}`" for n in registries[key.key]))
        group, _, variant = key.group.partition("=")
        # a scene's key is checked by that scene's modules (two scenes may share a name)
        modules = module_closure(scene_roots(SCENES[variant])) if group == "scene" else None
        allowed += [text for module, text in ranges.get(key.key, [])
                    if (modules is None or module in modules)
                    and not (key.key in registries and text.startswith("one of"))]
        key.allowed = "; ".join(allowed)
        if group == "scene":
            key.scenes = variant
            if key.key == "scene.name":  # the registry is listed once, above the tables
                key.meaning = "the scene (registry sphpf.scenes.SCENES); pick it as `scene=<name>`"
                key.allowed = f"`{variant}`"
            values = per_scene[variant]
            key.default = values.get(key.key, key.default)
        elif group == "model":
            key.scenes = ", ".join(n for n, s in SCENES.items() if "phase field" in s.needs
                                   and per_scene[n]["model.name"] == variant)
        else:
            key.scenes = ", ".join(sorted(read_by.get(key.key, [])))
        if group in ("geometry", "model"):
            options = per_variant.get((group, variant), [])
            key.scene_defaults = "; ".join(f"{group}={option}: {fmt(values.get(key.key))}"
                                           for option, values in options
                                           if values.get(key.key) != key.default)
        elif group != "scene":
            key.default = default_job.get(key.key, key.default)
            key.scene_defaults = "; ".join(
                f"scene={name}: {fmt(values.get(key.key))}"
                for name, values in per_scene.items()
                if key.key in values and values[key.key] != key.default)
    lines = [
        "# Configuration reference",
        "",
        "```{note}",
        "Generated from the schemas at every build of this site (`docs/_ext/"
        "config_reference.py`): the keys and their types come from the dataclasses of "
        "`sphpf/config.py` and the scenes' schemas, the defaults from composing the configs "
        "of `conf/`, the allowed values from the registries and the messages of the checks "
        "that refuse a value, and *read by* from the source of the modules each scene runs. "
        "See the module docstring of that script for the exact rules.",
        "```",
        "",
        "Set a key on the command line as `key=value` (`kernel.h=3`); pick a group's option "
        "as `group=option` (`kernel=mls_s4`). *Default* is the value in the default job "
        "(`python -m sphpf.run`); *other defaults* names the scenes (or options) whose bare "
        "default composes another value.",
        "",
        "Scenes (`scene=`): " + ", ".join(f"`{name}`" for name in SCENES) + "; each has its "
        "table of `scene.*` keys below, then the groups every scene shares.",
        "",
    ]
    for group in dict.fromkeys(k.group for k in keys):
        title = group or "top level"
        lines += [f"## `{title}`" if group else "## Top-level keys", ""]
        base = group.split("=")[0]
        if base and (ROOT / "conf" / base).is_dir() and "=" not in group:
            lines += ["Options (`" + base + "=`): " +
                      ", ".join(f"`{o}`" for o in option_names(base)
                                if not o.startswith("base_")), ""]
        if "=" in group and base in ("geometry", "model"):
            options = [o for o, _ in per_variant.get((base, group.split("=")[1]), [])]
            if options:
                lines += ["Options with this schema: " +
                          ", ".join(f"`{base}={o}`" for o in options), ""]
        lines += ["| key | what | type | default | allowed | other defaults | read by |",
                  "|---|---|---|---|---|---|---|"]
        for key in (k for k in keys if k.group == group):
            lines.append("| " + " | ".join([
                f"`{key.key}`", cell(key.meaning), cell(f"`{key.type}`"), fmt(key.default),
                cell(key.allowed), cell(key.scene_defaults), cell(key.scenes)]) + " |")
        lines.append("")
    lines += launcher_section()
    return "\n".join(lines) + "\n"


def launcher_section() -> list[str]:
    """The launchers of ``conf/hydra/launcher/`` and the keys each sets."""
    import yaml

    lines = ["## `hydra/launcher`", "",
             "Where a sweep's jobs run (`-m hydra/launcher=<option>`; the default runs them one "
             "after another in this process). Keys are set as `hydra.launcher.<key>=value`; "
             "the plugins' other keys are in their documentation (Hydra's joblib and submitit "
             "launchers).", "",
             "| option | key | value |", "|---|---|---|"]
    for path in sorted((ROOT / "conf" / "hydra" / "launcher").glob("*.yaml")):
        values = yaml.safe_load(path.read_text()) or {}
        for key, value in values.items():
            if key == "defaults":
                key, value = "(plugin)", ", ".join(map(str, value))
            lines.append(f"| `{path.stem}` | `{key}` | {cell(fmt(value))} |")
    return [*lines, ""]


def write_reference(app=None) -> Path:
    GENERATED.mkdir(exist_ok=True)
    path = GENERATED / PAGE_NAME
    text = reference()
    if not path.is_file() or path.read_text() != text:  # unchanged: no rebuild of the page
        path.write_text(text)
    return path


def setup(app):
    app.connect("builder-inited", write_reference)
    return {"parallel_read_safe": True, "version": "1"}
