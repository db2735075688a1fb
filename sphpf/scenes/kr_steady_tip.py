"""Scene ``kr_steady_tip``: the steady tip of a 2D Karma-Rappel dendrite against
sharp-interface theory (Karma & Rappel, Phys. Rev. E 57, 4323, 1998).

The case (``model=karma_rappel_1998``): eps4 = 0.05, Delta = 0.55 (``model.undercooling =
-0.55``), D = 2 (so lambda = D tau0 / (0.6267 W0^2) = 3.19, KR2), W0 = tau0 = 1, no
interface kinetics; the capillary length is ``d0 = a_1 W0 / lambda`` = 0.2770 W0
(:attr:`KarmaRappelParams.capillary_length`). Sharp-interface theory's steady tip
(solvability / Green's function, tabulated for this case by Karma & Rappel 1998 and by Kim,
Provatas, Goldenfeld & Dantzig, Phys. Rev. E 59, R2546, 1999): ``V d0 / D = 0.0170``
(:data:`THEORY_VELOCITY`), V = 0.1227 W0 / tau0; the 2D Ivantsov Peclet number of Delta,
``Delta = sqrt(pi P) e^P erfc(sqrt P)`` (:func:`ivantsov_peclet`, P = 0.2569), gives the
tip radius ``R = 2 D P / V`` = 8.37 W0.

The run is PFHub benchmark 3's on the narrow band (:func:`sphpf.scenes.pfhub_bm3.run`:
one quarter seed of radius ``scene.radius`` at the corner of the square
``[0, geometry.length]^2``, mirror walls, phi on band nodes of spacing ``narrow_band.spacing``
W0, U on domain particles of spacing ``particles.spacing`` W0), with this case's
defaults: a 400 W0 box (``geometry=kr_steady_tip``), heat particles at 1.6 W0 and band
nodes at 0.4 W0 when those keys are null, U stepped on the band's nodes too
(``narrow_band=fine_heat``: the coarse particles alone put V 6 % above theory at band 0.4,
with U on the band it is within 1.5 %), ``t_end`` 2000 tau0 when null. The quarter domain
holds the crystal's symmetry for ``model.theta0`` = 0 (tips along both walls) and 45
degrees (one tip along the diagonal); other angles are refused.

Recorded every ``scene.record_interval`` tau0, besides the benchmark's series: the tip's
position along the growth direction theta0 (the last phi = 0 crossing along the lattice row
y = 0, or the lattice diagonal, ``tip_position``) and the tip radius of a parabola fitted to
the phi = 0 contour's vertices within ``scene.fit_depth`` W0 of the tip
(:func:`sphpf.diagnostics.tip_parabola`, ``tip_radius``). From them: ``tip_velocity``, the
slope of the least-squares line through the tip positions of the last
``scene.velocity_window`` tau0 before each record, and the run's steady values (scalars
``steady_*``: the last window's V, ``V d0 / D``, its error against 0.0170, the change of V
over the last tenth of the run, the mean tip radius of the last window and its error
against 8.37 W0).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import xarray as xr
from scipy.optimize import brentq
from scipy.special import erfcx

from sphpf import ConfigError
from sphpf.config import fail
from sphpf.diagnostics import isocontour, last_crossing, tip_parabola
from sphpf.discretization.components import check_derived_spacing, check_domain
from sphpf.driver import probes as P
from sphpf.scenes import pfhub_bm3
from sphpf.scenes.pfhub_bm3 import model_params

#: Sharp-interface theory's steady tip velocity ``V d0 / D`` for this case (KR 1998).
THEORY_VELOCITY = 0.0170
DEFAULT_T_END = 2000.0  # tau0: V changes by < 0.3 % over the last tenth in every study run
HEAT_SPACING_PER_W0 = 1.6  # particles.spacing null
BAND_SPACING_PER_W0 = 0.4  # narrow_band.spacing null
ANGLES = (0.0, 45.0)  # model.theta0 the quarter domain's mirror walls admit


@dataclass
class KrSteadyTipScene:
    name: str = "kr_steady_tip"
    radius: float = 8.0  # seed radius R (phi = 0 on it), centred on the corner (0, 0)
    dt_safety: float = 0.9  # dt=auto takes this fraction of the explicit bound
    record_interval: float = 5.0  # tau0 between records
    velocity_window: float = 100.0  # tau0 of tip positions behind each tip velocity
    fit_depth: float = 4.0  # W0 behind the tip that the parabola fit reads


def ivantsov_peclet(undercooling: float) -> float:
    """P of the 2D Ivantsov parabola: ``|Delta| = sqrt(pi P) e^P erfc(sqrt P)``."""
    delta = abs(undercooling)
    return brentq(lambda P: math.sqrt(math.pi * P) * erfcx(math.sqrt(P)) - delta, 1e-12, 1e3,
                  xtol=1e-14)


def theory(params) -> dict:
    """The sharp-interface tip of these parameters: V, P and R (W0, tau0 units)."""
    velocity = THEORY_VELOCITY * params.diffusivity / params.capillary_length
    peclet = ivantsov_peclet(params.undercooling)
    return {"velocity": velocity, "peclet": peclet,
            "radius": 2.0 * params.diffusivity * peclet / velocity}


def resolved(config):
    """The config with this scene's spacings where ``particles.spacing`` and
    ``narrow_band.spacing`` are null (in W0)."""
    W0 = config.model.W0
    particles, nb = config.particles, config.narrow_band
    if particles.spacing is None:
        particles = dataclasses.replace(particles, spacing=HEAT_SPACING_PER_W0 * W0)
    if nb.spacing is None:
        nb = dataclasses.replace(nb, spacing=BAND_SPACING_PER_W0)
    return dataclasses.replace(config, particles=particles, narrow_band=nb)


def validate(config) -> None:
    if not config.narrow_band.enabled:
        raise ConfigError("narrow_band = off is not allowed for scene=kr_steady_tip: the "
                          "steady tip needs a large box, affordable on the band "
                          "(narrow_band=on)")
    if config.model.name != "karma_rappel":
        raise ConfigError(f"model = {config.model.name!r} is not allowed for "
                          "scene=kr_steady_tip: the case is the Karma-Rappel model "
                          "(model=karma_rappel_1998)")
    model_params(config)  # named model.<key>, before the spacings derived from W0 below
    if config.model.theta0 not in ANGLES:
        fail("model.theta0", config.model.theta0,
             f"one of {list(ANGLES)}: the quarter domain's mirror walls are symmetry planes "
             "of the crystal only for these")
    check_records(config)
    if config.particles.spacing is None:  # derived from model.W0: a refusal names that
        source = f"{HEAT_SPACING_PER_W0:g} model.W0"
        spacing = HEAT_SPACING_PER_W0 * config.model.W0
        check_derived_spacing(config, check_domain(config, spacing, source), spacing, source)
    config = resolved(config)
    pfhub_bm3.validate(config)


def check_records(config) -> None:
    """The record keys (``scene.record_interval``, ``velocity_window``, ``fit_depth``) and a
    run long enough for one velocity window (2D and 3D alike)."""
    scene = config.scene
    for key in ("record_interval", "velocity_window", "fit_depth"):
        value = getattr(scene, key)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            fail(f"scene.{key}", value, "a number > 0")
    if scene.velocity_window < 2 * scene.record_interval:
        fail("scene.velocity_window", scene.velocity_window,
             f">= 2 scene.record_interval (scene.record_interval = {scene.record_interval:g}): "
             "a slope needs two records")
    window = scene.velocity_window + scene.record_interval
    if config.steps is None and config.t_end is not None and config.t_end < window:
        fail("t_end", config.t_end, f">= scene.velocity_window + scene.record_interval "
             f"({window:g}): the run's end needs a whole velocity window")
    if config.steps is None and config.t_end is None and DEFAULT_T_END < window:
        # the run's length is the scene's default: the window the user set is what is refused
        fail("scene.velocity_window", scene.velocity_window, f"scene.velocity_window + "
             f"scene.record_interval ({window:g}) must fit in the run, t_end (null: the "
             f"scene's {DEFAULT_T_END:g}): a shorter window, or a larger t_end")


class TipShape:
    """The tip's position along the growth direction and its parabola radius at each record
    (module docstring), on the band's lattice: :meth:`probes` are its three records."""

    names = {"tip_position": ("tip position along the growth direction (phi = 0)", "W0"),
             "tip_radius": ("tip radius of the parabola fit to the phi = 0 contour", "W0"),
             "tip_fit_points": ("contour vertices in the parabola fit", "1")}

    def __init__(self, angle_degrees: float, length: float, depth: float):
        self.angle = math.radians(angle_degrees)
        self.diagonal = angle_degrees == 45.0
        self.length, self.depth = length, depth

    def ray(self, lattice) -> tuple[np.ndarray, np.ndarray]:
        """The inside lattice nodes on the growth direction's ray from (0, 0) and their
        distances: the row y = 0, or the diagonal x = y (both pass through lattice nodes)."""
        i0 = int(round(-lattice.origin[0] / lattice.spacing))
        j0 = int(round(-lattice.origin[1] / lattice.spacing))
        m = np.arange(min(lattice.nx - i0, lattice.ny - j0) if self.diagonal else lattice.nx - i0)
        ids = (j0 + (m if self.diagonal else 0)) * lattice.nx + i0 + m
        r = m * lattice.spacing * (math.sqrt(2.0) if self.diagonal else 1.0)
        keep = lattice.inside[ids]
        return ids[keep], r[keep]

    def __call__(self, lattice, phi: np.ndarray) -> dict:
        ids, r = self.ray(lattice)
        tip = last_crossing(r, phi[ids], 0.0)
        radius, fitted = math.nan, 0
        if math.isfinite(tip):
            radius, _, fitted = tip_parabola(self.tip_lines(lattice, phi, tip), self.angle,
                                             tip, self.depth)
        return {"tip_position": tip, "tip_radius": radius, "tip_fit_points": fitted}

    def probes(self) -> list:
        """One probe per record of :attr:`names`, the shape measured once a record."""
        def measure(key):
            def value(f):
                if "tip_shape" not in f.cache:
                    f.cache["tip_shape"] = self(f.lattice, f.lattice_psi)
                return f.cache["tip_shape"][key]
            return value
        return [P.Series(key, name, units, dtype=float, band=measure(key))
                for key, (name, units) in self.names.items()]

    def tip_lines(self, lattice, phi: np.ndarray, tip: float) -> list[np.ndarray]:
        """The phi = 0 contour in a square window around the tip (reach: the fit depth
        and a parabola of radius up to 20 depths across), cut to the box: past the walls
        only the ghost rows next to them hold phi, the rows beyond keep the seed's -1 and
        would close the arm's contour there."""
        reach = self.depth + math.sqrt(2.0 * 20 * self.depth * self.depth) + 2 * lattice.spacing
        centre = tip * np.array([math.cos(self.angle), math.sin(self.angle)])
        lo = np.floor((centre - reach - lattice.origin) / lattice.spacing).astype(int)
        hi = np.ceil((centre + reach - lattice.origin) / lattice.spacing).astype(int) + 1
        first = np.rint(-lattice.origin / lattice.spacing).astype(int)  # the node at 0
        last = np.rint((self.length - lattice.origin) / lattice.spacing).astype(int)
        i0, j0 = max(lo[0], first[0]), max(lo[1], first[1])
        i1, j1 = min(hi[0], last[0] + 1), min(hi[1], last[1] + 1)
        grid = phi.reshape(lattice.ny, lattice.nx)[j0:j1, i0:i1]
        x = lattice.origin[0] + lattice.spacing * np.arange(i0, i1)
        y = lattice.origin[1] + lattice.spacing * np.arange(j0, j1)
        return isocontour(grid, x, y, 0.0)


def window_velocity(t: np.ndarray, position: np.ndarray, window: float) -> np.ndarray:
    """At each record, the slope of the least-squares line through the positions recorded
    in ``[t - window, t]``; nan until a whole window has passed or with fewer than 2 finite
    positions in it."""
    t, position = np.asarray(t, float), np.asarray(position, float)
    velocity = np.full(len(t), math.nan)
    for k in range(len(t)):
        if t[k] - window < t[0] - 1e-9 * window:
            continue
        inside = (t >= t[k] - window - 1e-9 * window) & (t <= t[k]) & np.isfinite(position)
        if inside.sum() >= 2:
            velocity[k] = np.polyfit(t[inside], position[inside], 1)[0]
    return velocity


def steady_values(t, velocity, radius, window: float, params, expected: dict) -> dict:
    """The run's steady tip (module docstring): the last window's V, V d0 / D and its error,
    the relative change of V from 0.9 of the run to its end, the last window's mean radius
    (its error against ``expected``, :func:`theory`)."""
    t, velocity, radius = (np.asarray(a, float) for a in (t, velocity, radius))
    final = float(velocity[-1])
    earlier = float(np.interp(t[0] + 0.9 * (t[-1] - t[0]), t, velocity))
    last = t >= t[-1] - window
    tip_radius = float(np.nanmean(radius[last])) if np.isfinite(radius[last]).any() else math.nan
    scaled = final * params.capillary_length / params.diffusivity
    return {"steady_velocity": final, "steady_velocity_d0_over_D": scaled,
            "steady_velocity_error": scaled / THEORY_VELOCITY - 1.0,
            "steady_velocity_change": (final - earlier) / final,
            "steady_tip_radius": tip_radius,
            "steady_tip_radius_error": tip_radius / expected["radius"] - 1.0,
            "steady_peclet": tip_radius * final / (2.0 * params.diffusivity)}


STEADY_NAMES = {
    "steady_velocity": ("V over the last velocity window", "W0 / tau0"),
    "steady_velocity_d0_over_D": ("V d0 / D (theory: 0.0170)", "1"),
    "steady_velocity_error": ("V d0 / D / 0.0170 - 1", "1"),
    "steady_velocity_change": ("(V(end) - V(0.9 of the run)) / V(end)", "1"),
    "steady_tip_radius": ("mean parabola tip radius over the last velocity window", "W0"),
    "steady_tip_radius_error": ("tip radius / (2 D P / V_theory) - 1", "1"),
    "steady_peclet": ("R V / (2 D), the measured tip's Peclet number (Ivantsov: P)", "1"),
}


def run(config, checkpoints=None) -> xr.Dataset:
    """The case's run (module docstring); ``checkpoints`` as
    :func:`sphpf.scenes.pfhub_bm3.run`'s (the loop checkpoints and resumes)."""
    config = resolved(config)
    scene = config.scene
    params = model_params(config)
    observer = TipShape(config.model.theta0, config.geometry.length, scene.fit_depth)
    ds = pfhub_bm3.run(config, checkpoints, DEFAULT_T_END, scene.record_interval,
                       observer.probes())
    t = ds["t"].values
    velocity = window_velocity(t, ds["tip_position"].values, scene.velocity_window)
    ds["tip_velocity"] = ("time", velocity,
                          {"long_name": f"tip velocity: slope over the last "
                                        f"{scene.velocity_window:g} tau0", "units": "W0 / tau0"})
    expected = theory(params)
    for key, value in steady_values(t, velocity, ds["tip_radius"].values,
                                    scene.velocity_window, params, expected).items():
        name, units = STEADY_NAMES[key]
        ds[key] = ((), value, {"long_name": name, "units": units})
    ds.attrs.update({"capillary_length": params.capillary_length,
                     "theory_velocity_d0_over_D": THEORY_VELOCITY,
                     "theory_velocity": expected["velocity"],
                     "theory_peclet": expected["peclet"], "theory_tip_radius": expected["radius"]})
    return ds
