"""Scenes: what a run computes. Each scene is one module with a schema dataclass (its
``scene.*`` keys), ``validate(config)`` and ``run(config) -> xarray.Dataset``, and builds
only what it needs (``needs`` is recorded in the result file). Adding a scene is one module,
one line here and one file in ``conf/scene/``.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

from sphpf import ConfigError
from sphpf.plots import band as band_plots
from sphpf.plots import dendrite as dendrite_plots
from sphpf.plots import heat as heat_plots
from sphpf.scenes import (
    dendrite,
    dendrite_band,
    diffusion_1d,
    heat,
    kr_steady_tip,
    peaks,
    pfhub_bm3,
    pfhub_bm3_band,
)

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Scene:
    schema: type
    run: Callable
    validate: Callable
    needs: tuple[str, ...]
    plot: Callable | None = None  # plot(config, result_path): figures beside result.nc,
    # from sphpf.plots (drawn from the result file alone)
    resumable: bool = False  # run(config, checkpoints) checkpoints its loop and resumes


SCENES: dict[str, Scene] = {
    "peaks": Scene(peaks.PeaksScene, peaks.run, peaks.validate, ("interpolants",)),
    "diffusion_1d": Scene(
        diffusion_1d.Diffusion1DScene, diffusion_1d.run, diffusion_1d.validate,
        ("interpolants", "heat"),
    ),
    "heat": Scene(heat.HeatScene, heat.run, heat.validate,
                  ("geometry", "particles", "ghosts", "interpolants", "heat"), heat_plots.plot),
}


def _pfhub_run(config, checkpoints=None):
    """PFHub benchmark 3 on the whole square, or phi on the narrow band (``narrow_band=on``,
    whose loop checkpoints and resumes)."""
    if config.narrow_band.enabled:
        return pfhub_bm3_band.run(config, checkpoints)
    return pfhub_bm3.run(config)


def _pfhub_validate(config) -> None:
    pfhub_bm3.validate(config)
    pfhub_bm3_band.validate(config)
    if config.resume and not config.narrow_band.enabled:  # it would start over silently
        raise ConfigError("resume = true is not allowed for scene=pfhub_bm3 without "
                          "narrow_band=on: the whole-square loop writes no checkpoints")


SCENES["pfhub_bm3"] = Scene(pfhub_bm3.PfhubBm3Scene, _pfhub_run, _pfhub_validate,
                       ("geometry", "particles", "ghosts", "interpolants", "heat",
                        "phase field"), resumable=True)

SCENES["kr_steady_tip"] = Scene(kr_steady_tip.KrSteadyTipScene, kr_steady_tip.run,
                                kr_steady_tip.validate,
                                ("geometry", "particles", "ghosts", "interpolants", "heat",
                                 "phase field"), resumable=True)


def _dendrite_run(config, checkpoints=None):
    """The dendrite scenes: psi on the narrow band (``narrow_band=dendrite``, their
    default), or on every particle (``narrow_band=off``) or FD cell (``solver=fd``); all
    checkpoint their loop and resume."""
    if dendrite.band_on(config):
        return dendrite_band.run(config, checkpoints)
    if config.narrow_band.enabled:
        log.info("solver=%s steps psi on its whole grid: the narrow_band.* keys are not used",
                 config.solver.name)
    return dendrite.run(config, checkpoints)


def _dendrite_validate(config) -> None:
    dendrite.validate(config)
    dendrite_band.validate(config)


def _dendrite_plot(config, path) -> list:
    return dendrite_plots.plot(config, path) + band_plots.plot(config, path)


# The dendrite scenes share one module: they differ only in the initial phase field.
for _name, _schema in dendrite.SCHEMAS.items():
    SCENES[_name] = Scene(_schema, _dendrite_run, _dendrite_validate,
                          ("geometry", "particles", "ghosts", "interpolants", "heat",
                           "phase field"), _dendrite_plot, resumable=True)
