"""What names a run: its config as plain data and YAML, the hash that keys its resume and its
sweep's skip of complete members, and the keys in which two runs' configs differ. The config
is any dataclass tree (:class:`sphpf.config.Config`); nothing here validates it."""

from __future__ import annotations

import dataclasses
import hashlib
from typing import Any

import yaml

# How a run is carried out, not what it computes (a resumed run is the same run): unhashed
UNHASHED = ("resume", "output.checkpoint_every", "cache.enabled", "cache.dir")  # a hit == a miss


def flatten(tree: Any, prefix: str = "") -> dict[str, Any]:
    """Nested dicts and lists as ``{"a.b": leaf, "a.c.0": leaf}``."""
    if dataclasses.is_dataclass(tree) and not isinstance(tree, type):
        tree = dataclasses.asdict(tree)
    items = tree.items() if isinstance(tree, dict) else \
        enumerate(tree) if isinstance(tree, (list, tuple)) else None
    if items is None:
        return {prefix: tree}
    flat = {}
    for key, value in items:
        flat.update(flatten(value, f"{prefix}.{key}" if prefix else str(key)))
    return flat


def to_dict(config: Any) -> dict:
    """The config as plain nested dicts (for YAML, hashing and result attributes)."""
    return dataclasses.asdict(config)


def to_yaml(config: Any) -> str:
    return yaml.safe_dump(to_dict(config), sort_keys=False)


def hashed_dict(config: Any) -> dict:
    """The config's keys that decide what a run computes (all but :data:`UNHASHED`)."""
    tree = to_dict(config)
    for key in UNHASHED:
        *parents, leaf = key.split(".")
        node = tree
        for parent in parents:
            node = node.get(parent, {})
        node.pop(leaf, None)
    return tree


def config_hash(config: Any) -> str:
    """Short stable hash of the resolved config (less :data:`UNHASHED`): keys a run for
    resuming and for skipping complete sweep members."""
    text = yaml.safe_dump(hashed_dict(config), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def differing_keys(config: Any, other: dict) -> list[str]:
    """The dotted keys whose values differ between ``config`` and another run's config
    (``other``: its :func:`to_dict`, e.g. read back from YAML), :data:`UNHASHED` aside."""
    mine, theirs = flatten(hashed_dict(config)), flatten(other)
    return sorted(key for key in set(mine) | set(theirs)
                  if key not in UNHASHED and mine.get(key) != theirs.get(key))
