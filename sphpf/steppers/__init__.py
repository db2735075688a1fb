"""Steppers: the methods a scene's time loop runs (:mod:`sphpf.driver.loop`), one module each,
registered by name in :data:`METHODS`: ``particles`` (psi and T on every domain particle,
Eqs. 37-38), ``band`` (psi on the narrow band's lattice nodes, T on the domain particles,
paper section 3), ``gauss_band`` (psi on the mesh's Gauss points: section 3's own band,
Kobayashi's model only), ``grid`` (the finite-difference baseline) and ``grid3d`` (its 3D
counterpart, :mod:`sphpf.steppers.grid3d`), ``band3d`` (the cubic lattice
band of a 3D geometry: :mod:`sphpf.steppers.band3d`) and ``gauss_band3d`` (the Gauss points
of a 3D mesh: :mod:`sphpf.steppers.gauss_band3d`). Each steps both phase-field
models (its update is picked by the parameters' ``name``) and is built from the config and a
scene's :class:`Problem`; a checkpoint's arrays (``resume=``) rebuild it in the state it
had. Adding a method is one module here and one line in :data:`METHODS`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from sphpf.geometry import dimension
from sphpf.steppers.band import LatticeBandStepper
from sphpf.steppers.band3d import LatticeBand3Stepper
from sphpf.steppers.gauss_band import GaussBandStepper
from sphpf.steppers.gauss_band3d import GaussBand3Stepper
from sphpf.steppers.grid import GridStepper
from sphpf.steppers.grid3d import Grid3Stepper
from sphpf.steppers.particles import ParticleStepper


@dataclass(frozen=True)
class Problem:
    """What a scene tells a method: the model's ``params``; the spacing of the domain
    particles (or grid cells) and of the band (``band_spacing``, band only); the scene's
    end time when ``t_end`` is null; ``initial(domain, points) -> (psi0, theta0, T0)``: the
    initial phase field on the points, the orientation per point (None: ``params.theta0``
    everywhere) and the uniform initial temperature (U for Karma-Rappel)."""

    params: object
    spacing: float
    t_end: float
    initial: Callable
    band_spacing: float | None = None


METHODS = {"particles": ParticleStepper, "band": LatticeBandStepper,
           "gauss_band": GaussBandStepper, "grid": GridStepper, "grid3d": Grid3Stepper,
           "band3d": LatticeBand3Stepper, "gauss_band3d": GaussBand3Stepper}
#: the kinds of stepper that run a narrow band (their probes read the band's records)
BAND_KINDS = ("band", "gauss_band", "band3d")


def method_of(config, band: bool) -> str:
    """The method a run steps by: ``solver=fd`` the grid (``grid3d`` on a 3D geometry),
    else the band where the scene puts one (``band``: the lattice band, or the Gauss band
    with ``narrow_band.refinement=gauss``; ``band3d`` and ``gauss_band3d`` on a 3D
    geometry), else the particles."""
    if config.solver.name == "fd":
        return "grid3d" if dimension(config.geometry.name) == 3 else "grid"
    if not band:
        return "particles"
    gauss = config.narrow_band.refinement == "gauss"
    if dimension(config.geometry.name) == 3:
        return "gauss_band3d" if gauss else "band3d"
    return "gauss_band" if gauss else "band"


def build(config, problem: Problem, band: bool, resume: dict | None = None):
    """The stepper of :func:`method_of` for ``problem``; ``resume``: a checkpoint's arrays."""
    return METHODS[method_of(config, band)](config, problem, resume)
