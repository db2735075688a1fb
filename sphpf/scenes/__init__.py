"""Scenes: what a run computes. Each scene is one module with a schema dataclass (its
``scene.*`` keys), ``validate(config)`` and ``run(config) -> xarray.Dataset``, and builds
only what it needs (``needs`` is recorded in the result file). Adding a scene is one module,
one line here and one file in ``conf/scene/``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from . import diffusion_1d, peaks


@dataclass(frozen=True)
class Scene:
    schema: type
    run: Callable
    validate: Callable
    needs: tuple[str, ...]


SCENES: dict[str, Scene] = {
    "peaks": Scene(peaks.PeaksScene, peaks.run, peaks.validate, ("interpolants",)),
    "diffusion_1d": Scene(
        diffusion_1d.Diffusion1DScene, diffusion_1d.run, diffusion_1d.validate,
        ("interpolants", "heat"),
    ),
}
