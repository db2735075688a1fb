"""Scenes: what a run computes. Each scene is one module with a schema dataclass (its
``scene.*`` keys), ``validate(config)`` and ``run(config) -> xarray.Dataset``, and builds
only what it needs (``needs`` is recorded in the result file). A scene with a time loop is a
declaration: its model, spacings and initial fields (a :class:`sphpf.steppers.Problem`),
the methods it accepts and the probes it records; :mod:`sphpf.driver` runs it. Adding a
scene is one module, one line here and one file in ``conf/scene/``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

from sphpf.geometry import dimension
from sphpf.plots import band as band_plots
from sphpf.plots import crystal3d as crystal3d_plots
from sphpf.plots import dendrite as dendrite_plots
from sphpf.plots import heat as heat_plots
from sphpf.scenes import (
    dendrite,
    diffusion_1d,
    heat,
    kr_steady_tip,
    kr_steady_tip3d,
    peaks,
    pfhub_bm3,
    seed3d,
)


@dataclass(frozen=True)
class Scene:
    schema: type
    run: Callable
    validate: Callable
    needs: tuple[str, ...]
    plot: Callable | None = None  # plot(config, result_path): figures beside result.nc,
    # from sphpf.plots (drawn from the result file alone)
    resumable: bool = False  # run(config, checkpoints) checkpoints its loop and resumes
    dims: tuple[int, ...] = (2,)  # the geometries' dimensions it runs on (runner.validate)


SCENES: dict[str, Scene] = {
    "peaks": Scene(peaks.PeaksScene, peaks.run, peaks.validate, ("interpolants",), dims=(2, 3)),
    "diffusion_1d": Scene(
        diffusion_1d.Diffusion1DScene, diffusion_1d.run, diffusion_1d.validate,
        ("interpolants", "heat"), dims=(1,),
    ),
    "heat": Scene(heat.HeatScene, heat.run, heat.validate,
                  ("geometry", "particles", "ghosts", "interpolants", "heat"), heat_plots.plot,
                  dims=(2, 3)),
}


SCENES["pfhub_bm3"] = Scene(pfhub_bm3.PfhubBm3Scene, pfhub_bm3.run, pfhub_bm3.validate,
                       ("geometry", "particles", "ghosts", "interpolants", "heat",
                        "phase field"), resumable=True)

# 2D on the band, 3D on the FD grid (kr_steady_tip3d dispatches on the geometry's dimension)
SCENES["kr_steady_tip"] = Scene(kr_steady_tip.KrSteadyTipScene, kr_steady_tip3d.run_any,
                                kr_steady_tip3d.validate_any,
                                ("geometry", "particles", "ghosts", "interpolants", "heat",
                                 "phase field"), crystal3d_plots.plot, resumable=True,
                                dims=(2, 3))


def _dendrite_plot(config, path) -> list:
    return dendrite_plots.plot(config, path) + band_plots.plot(config, path)


def _seed_plot(config, path) -> list:
    if dimension(config.geometry.name) == 3:
        return crystal3d_plots.plot(config, path)
    return _dendrite_plot(config, path)


# The dendrite scenes share one module: they differ only in the initial phase field; seed
# runs in 3D too (seed3d dispatches on the geometry's dimension)
for _name, _schema in dendrite.SCHEMAS.items():
    SCENES[_name] = Scene(_schema, dendrite.run, dendrite.validate,
                          ("geometry", "particles", "ghosts", "interpolants", "heat",
                           "phase field"), _dendrite_plot, resumable=True)
SCENES["seed"] = dataclasses.replace(SCENES["seed"], run=seed3d.run_any,
                                     validate=seed3d.validate_any, plot=_seed_plot, dims=(2, 3))
