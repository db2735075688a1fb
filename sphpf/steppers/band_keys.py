"""The ``narrow_band.*`` keys of the lattice band (:mod:`sphpf.steppers.band`) and the Gauss
band (:mod:`sphpf.steppers.gauss_band`), whichever
scene runs it: the band's stencil kernel and the checks every band run makes before any
step. The band's spacing is the scene's (its units are the model's).
"""

from __future__ import annotations

import dataclasses

from sphpf.approx import FAMILIES
from sphpf.config import SolverConfig, fail
from sphpf.discretization import band_stencil
from sphpf.discretization.gauss_cloud import degrees
from sphpf.geometry import dimension

#: the band's refinement particles: a local lattice, or the mesh's Gauss points
REFINEMENTS = ("lattice", "gauss")
#: the Gauss band's latent heat to the domain particles (the lattice band's: transfer)
COUPLINGS = ("transfer", "shared")


def band_kernel(config):
    """The band stencil's kernel: the run's (``narrow_band.kernel`` null), or the family
    ``narrow_band.kernel`` at its own default support and degree (the run's kernel then
    serves the domain particles only)."""
    name = config.narrow_band.kernel
    if name is None or name == config.kernel.family:
        return config.kernel
    family = FAMILIES[name]
    return dataclasses.replace(config.kernel, family=name, h=family.default_h,
                               degree=family.default_degree)


def check_band_keys(config, spacing_unit: str = "") -> None:
    """The ``narrow_band.*`` keys every band scene shares: solver, refinement rule, the
    widths (in interface widths), the spacing (null or > 0, in ``spacing_unit``), tol."""
    nb = config.narrow_band
    if config.solver.name != "sph_pfm":
        fail("narrow_band.enabled", nb.enabled, "the narrow band runs with solver=sph_pfm")
    # the full-domain stepper's keys: the band steps on its own schedule, so a value other
    # than the default would be ignored
    default = SolverConfig()
    for key in ("heat_substeps", "weights", "bulk_tolerance"):
        value = getattr(config.solver, key)
        if value != getattr(default, key):
            fail(f"solver.{key}", value, f"{getattr(default, key)!r} with the narrow band, "
                 "which steps psi and T on its own schedule (narrow_band.psi_dt_safety); "
                 "narrow_band=off takes it")
    if nb.refinement not in REFINEMENTS:
        fail("narrow_band.refinement", nb.refinement, " or ".join(REFINEMENTS))
    if nb.refinement == "gauss":
        check_gauss_keys(config)
    if nb.coupling not in COUPLINGS or (nb.coupling != "transfer" and
                                        nb.refinement != "gauss"):
        fail("narrow_band.coupling", nb.coupling, "transfer, or shared with "
             "narrow_band.refinement=gauss")
    for key in ("half_width", "rebuild_margin"):
        value = getattr(nb, key)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            fail(f"narrow_band.{key}", value, "a number > 0 (interface widths)")
    if nb.spacing is not None and (isinstance(nb.spacing, bool) or not isinstance(
            nb.spacing, (int, float)) or not nb.spacing > 0):
        fail("narrow_band.spacing", nb.spacing, f"null or a number > 0{spacing_unit}")
    if not 0 < nb.tol < 0.5:
        fail("narrow_band.tol", nb.tol, "in (0, 0.5)")
    for key in ("fine_heat", "fine_heat_rkl2"):
        if not isinstance(getattr(nb, key), bool):
            fail(f"narrow_band.{key}", getattr(nb, key), "true or false")
    if dimension(config.geometry.name) == 2:  # the 3D band's coupling keys
        for key, default in (("fine_heat_feedback", "none"), ("fine_heat_ring", "trilinear")):
            if getattr(nb, key) != default:
                fail(f"narrow_band.{key}", getattr(nb, key), f"{default} in 2D (the 3D "
                     "band's)")
    # 3D's kinds are the 3D band's own (band_stencil3d.KINDS, checked by check_band3d)
    if dimension(config.geometry.name) == 2 and nb.stencil not in band_stencil.STENCILS:
        fail("narrow_band.stencil", nb.stencil, " or ".join(band_stencil.STENCILS))
    if nb.kernel is not None and nb.kernel not in FAMILIES:
        fail("narrow_band.kernel", nb.kernel, "null (the run's kernel) or one of " +
             ", ".join(FAMILIES))


def check_gauss_keys(config) -> None:
    """What the Gauss band (``narrow_band.refinement=gauss``) does not take, each refused in
    one line naming its key: it steps Kobayashi's psi (Karma-Rappel's phi too in 3D; by any
    ``solver.integrator``) at its own bound on the Gauss points of ``particles=mesh``, T on
    the domain particles (and with ``narrow_band.fine_heat`` on the band; a given ``dt`` and
    ``dt=adaptive`` are refused: the step is the band operator's bound)."""
    nb = config.narrow_band
    rules = degrees(dimension(config.geometry.name))
    refused = [
        (config.model.name != "kobayashi" and dimension(config.geometry.name) == 2, "model",
         config.model.name, "kobayashi in 2D (the 2D Karma-Rappel scenes run the lattice "
         "band: narrow_band.refinement=lattice)"),
        (config.particles.distribution != "mesh", "particles",
         config.particles.distribution, "mesh (its cells hold the Gauss points)"),
        (isinstance(nb.gauss_degree, bool) or nb.gauss_degree not in rules,
         "narrow_band.gauss_degree", nb.gauss_degree,
         ", ".join(map(str, rules)) + " (the other rules have a negative weight)"),
        (nb.fine_heat_rkl2, "narrow_band.fine_heat_rkl2", nb.fine_heat_rkl2, "false with "
         "narrow_band.refinement=gauss (U on the Gauss band takes Euler substeps)"),
        (nb.stencil != "plain", "narrow_band.stencil", nb.stencil, "plain with "
         "narrow_band.refinement=gauss (the isotropic correction is a lattice stencil's)"),
        (_dt(config) not in ("auto", None), "dt", _dt(config), "auto or null with "
         "narrow_band.refinement=gauss (its step is the band operator's own bound)")]
    for bad, key, value, allowed in refused:
        if bad:
            fail(key, value, allowed)


def _dt(config):
    """The run's ``dt`` as given (``dt``, else ``model.dt``): ``adaptive`` included."""
    return config.dt if config.dt is not None else config.model.dt


def check_half_width(nb, reach: float, width: float) -> None:
    """``narrow_band.half_width`` (interface widths of ``width``) must exceed the rebuild
    margin plus one stencil radius ``reach``: else a node in the stencil of a watched node
    falls outside the band before a rebuild."""
    needed = nb.rebuild_margin + reach / width
    if nb.half_width <= needed:
        fail("narrow_band.half_width", nb.half_width,
             f"the band is too narrow for its interface: it must exceed "
             f"narrow_band.rebuild_margin ({nb.rebuild_margin:g}) plus one stencil radius "
             f"({reach:.4g} = {reach / width:.3g} interface widths of {width:.4g}), i.e. > "
             f"{needed:.3g}")
