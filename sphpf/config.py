"""Configuration schemas and validation.

Plain dataclasses: Hydra registers them in its ConfigStore at the entry point
(``sphpf.run``), and the library takes them without Hydra. Every range check lives in
:func:`validate`, whose messages name the key, the value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from dataclasses import dataclass, field
from typing import Any

import yaml

from . import ConfigError
from .approx import FAMILIES


@dataclass
class KernelConfig:
    """Interpolant family and its parameters (``kernel=<name>`` picks a conf/kernel file)."""

    family: str = "rbf_ge"  # registry name in sphpf.approx.FAMILIES
    h: float = 2.5  # support radius, in particle spacings
    gamma: float = 0.01  # RBF shape parameter (Eqs. 40-41); conf files set ${gamma}
    degree: int = 1  # polynomial degree: RBF augmentation 0-2, MLS basis 1-2, SPH 0
    max_condition: float = 1e30  # refuse local systems worse conditioned than this
    max_reproduction_error: float = 1e-6  # refuse weights that lose polynomial consistency


@dataclass
class ParticlesConfig:
    """Particle distribution (``particles=<name>``)."""

    distribution: str = "lattice"
    n: int = 81  # particles per side, for scenes on a structured square (peaks)
    spacing: float | None = None  # particle spacing; null: the scene's default
    jitter: float = 0.0  # random displacement of lattice particles, fraction of spacing
    seed: int = 0  # random seed for jittered/random particles


@dataclass
class OutputConfig:
    """What a run writes beside ``result.nc``."""

    every: int = 100  # steps between recorded diagnostics in time loops
    plot: bool = True  # save a PNG figure beside result.nc where the scene has one


@dataclass
class Config:
    """A whole run. ``scene`` is the schema of the chosen scene (see ``sphpf.scenes``)."""

    scene: Any = None
    kernel: KernelConfig = field(default_factory=KernelConfig)
    particles: ParticlesConfig = field(default_factory=ParticlesConfig)
    output: OutputConfig = field(default_factory=OutputConfig)
    gamma: float = 0.01  # RBF shape parameter, the top-level key of `kernel=rbf_ge gamma=0.01`
    seed: int = 0  # master random seed
    dt: Any = None  # time step: a number, "auto" (from the stability bound) or null (scene default)
    steps: int | None = None  # number of time steps (null: from t_end)
    t_end: float | None = None  # end time (null: the scene's default)


def _fail(key: str, value: Any, allowed: str) -> None:
    raise ConfigError(f"{key} = {value!r} is not allowed: {allowed}")


def _positive(key: str, value: Any) -> None:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0 \
            or not math.isfinite(value):
        _fail(key, value, "must be a finite number > 0")


def validate(config: Config) -> Config:
    """Check every range; raise :class:`ConfigError` naming the first bad key."""
    from .scenes import SCENES  # late: scenes import the library

    scene = config.scene
    if scene is None or getattr(scene, "name", None) not in SCENES:
        _fail("scene", getattr(scene, "name", scene), f"one of {sorted(SCENES)}")
    kernel = config.kernel
    if kernel.family not in FAMILIES:
        _fail("kernel.family", kernel.family, f"one of {sorted(FAMILIES)}")
    _positive("kernel.h", kernel.h)
    if kernel.h < 1.0:
        _fail("kernel.h", kernel.h, "the support radius must cover at least 1 particle spacing")
    family = FAMILIES[kernel.family]
    if family.uses_gamma:
        _positive("gamma", kernel.gamma)
    allowed_degrees = {"sph": (0,), "rbf": (0, 1, 2), "mls": (1, 2)}[kernel.family[:3]]
    if kernel.degree not in allowed_degrees:
        _fail("kernel.degree", kernel.degree, f"{kernel.family} takes one of {allowed_degrees}")
    _positive("kernel.max_condition", kernel.max_condition)
    _positive("kernel.max_reproduction_error", kernel.max_reproduction_error)
    particles = config.particles
    if particles.distribution not in ("lattice",):
        _fail("particles.distribution", particles.distribution, "one of ['lattice']")
    if not isinstance(particles.n, int) or particles.n < 5:
        _fail("particles.n", particles.n, "an integer >= 5 particles per side")
    if particles.spacing is not None:
        _positive("particles.spacing", particles.spacing)
    if not 0.0 <= particles.jitter < 0.5:
        _fail("particles.jitter", particles.jitter, "a fraction of the spacing in [0, 0.5)")
    if not isinstance(config.output.every, int) or config.output.every < 1:
        _fail("output.every", config.output.every, "an integer >= 1")
    if config.dt is not None and config.dt != "auto":
        _positive("dt", config.dt)
    if config.steps is not None and (not isinstance(config.steps, int) or config.steps < 0):
        _fail("steps", config.steps, "an integer >= 0")
    if config.t_end is not None:
        _positive("t_end", config.t_end)
    SCENES[scene.name].validate(config)
    return config


def to_dict(config: Config) -> dict:
    """The config as plain nested dicts (for YAML, hashing and result attributes)."""
    return dataclasses.asdict(config)


def to_yaml(config: Config) -> str:
    return yaml.safe_dump(to_dict(config), sort_keys=False)


def config_hash(config: Config) -> str:
    """Short stable hash of the resolved config: keys a run for resuming sweeps."""
    text = yaml.safe_dump(to_dict(config), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
