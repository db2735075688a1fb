"""Scenes ``seed``, ``multi_seed`` and ``planar``: Kobayashi's dendritic solidification of a
pure undercooled melt (paper sections 4.2-4.4), declared for the driver
(:mod:`sphpf.driver`): psi on the narrow band (their default, :mod:`sphpf.steppers.band`),
on every particle (``narrow_band=off``) or on the FD grid (``solver=fd``, square domains).

The three scenes differ only in their initial phase field (melt at ``T = 1 - undercooling``
everywhere): one circular seed, ``count`` seeds with their own orientation (random from
``seed``; each particle takes the orientation of its nearest seed, paper Figs. 26-30), or a
planar front with small random perturbations (Fig. 31). Defaults: psi at 2 eps_bar (0.02,
the paper's; :func:`scene_spacing`: on every particle or FD cell, or on the band), t_end 0.2.

Recorded every ``output.every`` steps (:func:`probes`): ``t``, ``solid_fraction``,
``tip_distance`` (single seed: the largest distance from the centre at which psi = 0.5 along
each preferred growth direction theta0 + 2 pi k / mode, by meshfree interpolation along
rays, Eq. 34), ``tip_distance_arm(time, arm)``, ``tip_velocity``, ``wall_gap``, ``psi_min``,
``psi_max``, and on the band its own records (band size, rebuilds, margin, the latent heat's
two sides); ``output.snapshots`` copies of psi and T on the domain particles (FD: the final
fields) and the final 0.5-isocontour. The band measures solid fraction and tips on its
lattice (its finer resolution). A blow-up (NaN, psi outside [-0.1, 1.1]) stops the run: the
result keeps everything up to the last good record and names the step and the place.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass

import numpy as np
import xarray as xr

from sphpf import ConfigError
from sphpf.config import fail
from sphpf.discretization import band
from sphpf.discretization.components import check_derived_spacing, check_domain
from sphpf.driver import outputs
from sphpf.driver import probes as P
from sphpf.driver.run import run_scene
from sphpf.io import Checkpoints
from sphpf.models.kobayashi import KobayashiParams
from sphpf.scenes.seeding import check_initial_solid, initial_psi, seed_centres
from sphpf.steppers import BAND_KINDS, Problem, build
from sphpf.steppers.band_keys import band_kernel, check_band_keys, check_half_width

log = logging.getLogger(__name__)

DEFAULT_T_END = 0.2  # the paper's section 4.3 comparison time
# default particle (and FD grid) spacing: this many per eps_bar, 0.02 at the paper's
# eps_bar = 0.01; coarser spacings under-resolve the interface (at 0.04 the two
# discretizations' tips differ by 25 %)
SPACING_PER_EPS_BAR = 2.0
# with the band the domain particles carry T alone, this many band spacings apart (band 0.02
# on particles 0.04: within 1.3 % of the full run at 0.02, README "Narrow band")
DOMAIN_PER_BAND_SPACING = 2.0


def band_on(config) -> bool:
    """``narrow_band.enabled`` with ``solver=sph_pfm`` (``solver=fd`` takes no band)."""
    return bool(config.narrow_band.enabled) and config.solver.name == "sph_pfm"


def scene_spacing(config) -> float:
    """``particles.spacing``; if null 2 eps_bar, with the band 2 x (narrow_band.spacing or that)."""
    if config.particles.spacing:
        return config.particles.spacing
    resolution = SPACING_PER_EPS_BAR * config.model.eps_bar
    if band_on(config):
        return DOMAIN_PER_BAND_SPACING * (config.narrow_band.spacing or resolution)
    return resolution


def spacing_source(config) -> str:
    """What a null ``particles.spacing`` follows, for a refusal to name the user's key."""
    if not band_on(config):
        return f"{SPACING_PER_EPS_BAR:g} model.eps_bar"
    if config.narrow_band.spacing:
        return f"{DOMAIN_PER_BAND_SPACING:g} narrow_band.spacing"
    return f"{DOMAIN_PER_BAND_SPACING * SPACING_PER_EPS_BAR:g} model.eps_bar"


def band_spacing(config) -> float:
    """``narrow_band.spacing``, or half the domain particles' spacing when it is null."""
    return config.narrow_band.spacing or 0.5 * scene_spacing(config)


@dataclass
class SeedScene:
    name: str = "seed"
    radius: float = 0.1  # seed radius
    centre: list | None = None  # seed centre; null: the domain's centre
    width: float = 0.0  # initial interface width (0: sharp; >0: tanh profile of that width)
    dt_safety: float = 0.9  # dt=auto takes this fraction of the explicit bound


@dataclass
class MultiSeedScene:
    name: str = "multi_seed"
    count: int = 7  # number of seeds (the paper's Fig. 30)
    radius: float = 0.1  # seed radius
    min_gap: float = 0.5  # smallest distance between seed centres and from the walls
    seed: int = 0  # random positions and orientations (conf: ${seed})
    centres: list | None = None  # explicit centres [[x, y], ...] (count, min_gap unused)
    width: float = 0.0
    dt_safety: float = 0.9


@dataclass
class PlanarScene:
    name: str = "planar"
    height: float = 0.3  # mean front position above the domain's bottom
    amplitude: float = 0.02  # random perturbation amplitude of the front
    modes: int = 12  # perturbation: random Fourier modes along the front
    seed: int = 0
    width: float = 0.0
    dt_safety: float = 0.9


SCHEMAS = {"seed": SeedScene, "multi_seed": MultiSeedScene, "planar": PlanarScene}


def validate(config) -> None:
    if band_on(config):  # the band's own keys first: a null particles.spacing follows them
        check_band_keys(config)
    # the geometry's own parameters, named geometry.<key>, and the particle count
    domain = check_domain(config, scene_spacing(config), spacing_source(config))
    scene = config.scene
    positive = ("height",) if scene.name == "planar" else ("radius",)
    for key in positive:
        if not getattr(scene, key) > 0:
            raise ConfigError(f"scene.{key} = {getattr(scene, key)!r} is not allowed: must be > 0")
    for key in ("width",) + (("amplitude",) if scene.name == "planar" else ()):
        if not getattr(scene, key) >= 0:
            raise ConfigError(f"scene.{key} = {getattr(scene, key)!r} is not allowed: must be "
                              ">= 0")
    if scene.name == "multi_seed" and scene.centres is not None:
        try:
            centres = np.asarray(scene.centres, dtype=float)
        except (TypeError, ValueError):
            centres = np.empty(0)
        if centres.ndim != 2 or centres.shape[1] != 2 or len(centres) < 1:
            raise ConfigError(f"scene.centres = {scene.centres!r} is not allowed: a list of "
                              "[x, y] pairs")
    if scene.name == "multi_seed" and scene.count < 1:
        raise ConfigError(f"scene.count = {scene.count!r} is not allowed: at least 1 seed")
    if not 0 < scene.dt_safety <= 1:
        raise ConfigError(f"scene.dt_safety = {scene.dt_safety!r} is not allowed: in (0, 1]")
    if config.geometry.name == "bar":
        raise ConfigError(f"geometry = 'bar' is not allowed for scene={scene.name} (a 2D scene)")
    if config.solver.name not in ("sph_pfm", "fd"):
        raise ConfigError(f"solver = {config.solver.name!r} is not allowed: one of "
                          "['sph_pfm', 'fd']")
    if config.solver.name == "fd" and config.geometry.name != "square":
        raise ConfigError(f"solver=fd runs on geometry=square only, not {config.geometry.name!r}")
    if config.model.name != "kobayashi":
        raise ConfigError(f"model = {config.model.name!r} is not allowed for scene="
                          f"{scene.name}: its solvers step Kobayashi's model (model=kobayashi)")
    model_params(config)  # the model's ranges, named as model.<key>
    check_initial_solid(config, domain)
    check_derived_spacing(config, domain, scene_spacing(config), spacing_source(config))
    if band_on(config):
        validate_band(config)


def validate_band(config) -> None:
    """The ``narrow_band.*`` keys past :func:`check_band_keys` (``validate`` checks those
    first); a band too narrow for its interface is refused here."""
    nb = config.narrow_band
    psi_safety = nb.psi_dt_safety
    if psi_safety is not None and (isinstance(psi_safety, bool) or not isinstance(
            psi_safety, (int, float)) or not 0 < psi_safety <= 1):
        fail("narrow_band.psi_dt_safety", psi_safety, "null (scene.dt_safety) or in (0, 1]")
    model = config.model
    if nb.fine_heat and model.conductivity_liquid != model.conductivity_solid:
        fail("narrow_band.fine_heat", nb.fine_heat, "false (or narrow_band=off) when "
             f"model.conductivity_liquid ({model.conductivity_liquid:g}) and "
             f"model.conductivity_solid ({model.conductivity_solid:g}) differ (U on the band "
             "steps one conductivity)")
    width = band.interface_width(config.model.eps_bar)
    spacing = band_spacing(config)
    if spacing > 0.5 * width:
        fail("narrow_band.spacing" if nb.spacing else "narrow_band.spacing (null: half "
             "particles.spacing)", spacing, f"at least 2 band nodes per interface width "
             f"(width {width:.4g} = {band.WIDTH_PER_EPS_BAR:.3g} model.eps_bar): <= "
             f"{0.5 * width:.4g}")
    check_half_width(nb, band_kernel(config).h * spacing, width)


def model_params(config) -> KobayashiParams:
    """The model's parameters (``model.*``, theta0 in degrees) as KobayashiParams (radians)."""
    values = {f.name: getattr(config.model, f.name) for f in dataclasses.fields(KobayashiParams)}
    values["theta0"] = math.radians(values["theta0"])
    try:
        return KobayashiParams(**values)
    except ConfigError as err:
        raise ConfigError(str(err).replace("KobayashiParams.", "model.")) from err




# --------------------------------------------------------------------------- the run


def problem(config) -> Problem:
    """What the methods need of this scene: the model, the spacings, the initial fields."""
    params = model_params(config)

    def initial(domain, points):
        psi0, _, theta0 = initial_psi(config, domain, points)
        return psi0, theta0, params.T_melt

    return Problem(params, scene_spacing(config), DEFAULT_T_END, initial,
                   band_spacing(config) if band_on(config) else None)


def probes(config, centres: np.ndarray, band_run: bool) -> list:
    """What the scene records: the tips of a single seed, solid fraction, the wall gap, the
    range of psi; on the band its own records too."""
    params = model_params(config)
    centre = centres[0] if config.scene.name == "seed" else None
    chosen = [P.SolidFraction(), P.TipRays(centre, params.theta0, params.mode), P.WallGap(),
              P.PhaseExtreme("psi_min", low=True), P.PhaseExtreme("psi_max", low=False)]
    if band_run:
        chosen += [*P.band_probes(
            "K sum_b V_b (psi_b - psi_b^0), latent heat released on the band",
            "sum_d V_d (T_d - T_d^0) on the domain particles (latent heat plus the heat "
            "operator's drift)"),
            P.Series("band_solid", "sum_b V_b psi_b over the band's nodes in the domain "
                     "(unclipped: latent_released is K times its gain)",
                     band=lambda f: float(f.lattice.volume[f.inside] @
                                          f.lattice_psi[f.inside]),
                     gauss_band=lambda f: float(f.cloud.volume[:f.cloud.n] @
                                                f.cloud_psi[:f.cloud.n]))]
    return chosen


NAMES = {"psi": "phase field (1 solid, 0 liquid)", "T": "temperature (T_eq = 1)"}


def run(config, checkpoints: Checkpoints | None = None) -> xr.Dataset:
    """The scene's result; ``checkpoints`` (optional) saves the loop's state every
    ``output.checkpoint_every`` steps and on a stop request, and holds the state to resume
    from (whose time steps are taken as they were: the spectra may differ in last bits)."""
    resume = checkpoints.resume[0] if checkpoints is not None and checkpoints.resume else None
    if config.narrow_band.enabled and not band_on(config):
        log.info("solver=%s steps psi on its whole grid: the narrow_band.* keys are not used",
                 config.solver.name)
    stepper = build(config, problem(config), band_on(config), resume)
    centres = seed_centres(config, stepper.domain)
    chosen = probes(config, centres, stepper.kind in BAND_KINDS)
    ds, outcome = run_scene(config, stepper, chosen, DEFAULT_T_END, checkpoints, names=NAMES,
                            headline=("tip_distance_arm", "solid_fraction"),
                            snapshots=stepper.kind != "grid")
    final = stepper.final_fields(outcome.last)
    contour = P.Contour()(final)
    centre = centres[0] if config.scene.name == "seed" else None
    ds = ds.assign({
        "contour_x": ("contour_point", contour[:, 0],
                      {"long_name": "final psi = 0.5 isocontour, x (NaN between lines)",
                       "units": "1"}),
        "contour_y": ("contour_point", contour[:, 1],
                      {"long_name": "final psi = 0.5 isocontour, y", "units": "1"}),
        "seed_x": ("seed", centres[:, 0], {"units": "1"}),
        "seed_y": ("seed", centres[:, 1], {"units": "1"}),
        **outputs.walls(stepper.domain)})
    ds.attrs["arm_count"] = P.arms(final, contour, centre)
    return ds
