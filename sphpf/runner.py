"""Run one configuration: validate (generic keys, then the scene's), run its scene, write
``result.nc``. No Hydra here."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numba

from sphpf import NumericalError, RunInterrupted, __version__
from sphpf.config import Config, config_hash, fail, to_yaml, validate_generic
from sphpf.io import save
from sphpf.scenes import SCENES

log = logging.getLogger(__name__)

RESULT_NAME = "result.nc"


def validate(config: Config) -> Config:
    """Every check a run makes before building anything: the generic keys
    (:func:`sphpf.config.validate_generic`), then the scene's own (which builds the domain,
    if it has one, to check the spacing against it). Raises :class:`sphpf.ConfigError`
    naming the key."""
    name = getattr(config.scene, "name", config.scene)
    if name not in SCENES:
        fail("scene", name, f"one of {sorted(SCENES)}")
    scene = SCENES[name]
    validate_generic(config, scene.needs)
    scene.validate(config)
    return config


def run(config: Config, out_dir: str | Path) -> Path:
    """Run ``config`` and write its result file into ``out_dir``; return the file's path.

    Raises :class:`sphpf.ConfigError` for bad input and :class:`sphpf.NumericalError`
    when a numerical construction fails, both before any long computation where possible.
    """
    validate(config)
    scene = SCENES[config.scene.name]
    log.info("scene %s (builds: %s), kernel %s", config.scene.name, ", ".join(scene.needs),
             config.kernel.family)
    start = time.perf_counter()
    dataset = scene.run(config)
    wall = time.perf_counter() - start
    dataset.attrs.update(
        {
            "title": f"sphpf {config.scene.name} run",
            "Conventions": "CF-1.8",
            "sphpf_version": __version__,
            "scene": config.scene.name,
            "scene_needs": ", ".join(scene.needs),
            "kernel": config.kernel.family,
            "wall_seconds": wall,
            "numba_threads": numba.get_num_threads(),
            "config": to_yaml(config),
            "config_hash": config_hash(config),
        }
    )
    path = save(dataset, Path(out_dir) / RESULT_NAME)
    log.info("wrote %s (%.2f s)", path, wall)
    if scene.plot is not None:
        for figure in scene.plot(config, path):
            log.info("wrote %s", figure)
    status = dataset.attrs.get("status", "completed")
    if status.startswith("interrupted"):
        raise RunInterrupted(f"{status} ({path})")
    if status != "completed":  # e.g. a blow-up: the file holds the last good state
        raise NumericalError(f"{status} ({path})")
    return path
