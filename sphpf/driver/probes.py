"""Probes (as MOOSE's Postprocessors): each diagnostic is one small object with its name, units
and long name (so ``result.nc`` describes itself), measured from a stepper's fields at each
record (:mod:`sphpf.driver.loop`). A scene chooses its probes; adding one is one class here
and one line in the scene's list.

A probe measures each kind of stepper it supports by a method named after the kind
(``particles``, ``band``, ``gauss_band``, ``grid``, ``grid3d``, ``band3d``), because each
method measures on its own points: the particles with their volumes, the band on its lattice
or Gauss points (its finer resolution), the grid on its cells. The fields a method's view offers
(``stepper.fields()``):

- every kind: ``params`` (the model's), ``x`` and ``volume`` (the result's nodes: domain
  particles or cells), ``psi`` and ``T`` on them, ``cache`` (a dict for values probes of one
  record share);
- ``particles``: ``domain``, ``spacing``, ``psi_all`` (with ghosts), ``wall_distance``,
  ``gradient()`` (Eq. 19 of psi on the domain particles);
- ``band``: ``lattice``, ``lattice_x``, ``lattice_psi`` (the whole key grid), ``phase``
  (it on [0, 1]), ``sets`` (the band's index sets), ``inside`` (the lattice nodes in the
  domain), ``stepper`` (:class:`sphpf.solvers.band.BandStepper`), ``rebuilds``,
  ``heat_gained``, ``domain``, ``wall_distance``;
- ``gauss_band``: ``cloud`` (the Gauss points and their ghosts,
  :class:`sphpf.discretization.gauss_cloud.GaussCloud`), ``cloud_psi`` (psi on them),
  ``sets``, ``pairs`` (neighbour pairs for the 0.5 crossings), ``stepper``, ``rebuilds``,
  ``heat_gained``, ``domain``, ``wall_distance``;
- ``grid``: ``grid`` (:class:`sphpf.solvers.fd.Grid`), ``state`` (padded fields),
  ``field`` (psi on the cells, (ny, nx));
- ``grid3d``: the same of the 3D grid (:class:`sphpf.solvers.fd3d.Grid3`, ``field``
  (nz, ny, nx));
- ``band3d``: ``lattice`` (:class:`sphpf.discretization.band3d.Lattice3`),
  ``lattice_psi`` (phi on the whole key grid), ``phase``, ``sets``, ``stepper``
  (:class:`sphpf.solvers.band3d.Band3Stepper`), ``rebuilds``, ``heat_gained``, ``domain``.
"""

from __future__ import annotations

import math

import numpy as np

from sphpf.diagnostics import (
    arm_count,
    isocontour,
    scattered_on_grid,
    solid_fraction,
    tip_distance_grid,
)
from sphpf.discretization import band3d, band_marks
from sphpf.discretization.band import band_margin
from sphpf.driver.outputs import UNIT, contour_lines
from sphpf.probes import RayProbe, final_contour
from sphpf.solvers.band import phase_of


class Probe:
    """One diagnostic: ``name`` (the record's and the result variable's), ``long_name``,
    ``units``, ``dims`` past ``time``; a method per stepper kind it measures."""

    name = ""
    long_name = ""
    units = "1"
    dims: tuple[str, ...] = ()
    dtype = None  # the result variable's dtype (None: as the values come)

    def __call__(self, fields):
        return getattr(self, fields.kind)(fields)

    def measures(self, kind: str) -> bool:
        return callable(getattr(self, kind, None))

    def variables(self, values: list, t: np.ndarray) -> dict:
        """The result's variables from this probe's records (over ``time``)."""
        return {self.name: (("time", *self.dims), np.asarray(values, dtype=self.dtype),
                            {"long_name": self.long_name, "units": self.units})}


class Series(Probe):
    """A probe of any name and long name over one function per kind (``kind=function``)."""

    def __init__(self, name: str, long_name: str, units: str = "1", dtype=None,
                 **measure):
        self.name, self.long_name, self.units, self.dtype = name, long_name, units, dtype
        for kind, function in measure.items():
            setattr(self, kind, function)


# --------------------------------------------------------------------------- the phase


class SolidFraction(Probe):
    name = "solid_fraction"
    long_name = "volume fraction with psi clipped to [0, 1]"

    def particles(self, f):
        return solid_fraction(f.psi, f.volume)

    def band(self, f):  # every inside lattice node, weighed as the full run weighs particles
        volume = f.lattice.volume[f.inside]
        return float(np.clip(f.lattice_psi[f.inside], 0.0, 1.0) @ volume / volume.sum())

    def gauss_band(self, f):  # every Gauss point, by its Gauss weight
        return solid_fraction(f.cloud_psi[:f.cloud.n], f.cloud.volume[:f.cloud.n])

    def grid(self, f):
        return solid_fraction(f.field, f.grid.dx**2)

    def grid3d(self, f):
        return solid_fraction(f.field, f.grid.dx**3)

    def band3d(self, f):  # every inside node of the 3D key grid, by its cell's volume
        return float(np.clip(f.lattice_psi, 0.0, 1.0) @ f.lattice.volume / f.lattice.volume.sum())


class PhaseExtreme(Probe):
    """The smallest (``low``) or largest psi on the nodes that step it: the particles, the
    band's active nodes, the cells."""

    def __init__(self, name: str, low: bool):
        self.name, self.low = name, low
        self.long_name = f"{'min' if low else 'max'} {name.split('_')[0]}"

    def _of(self, values) -> float:  # finite: the blow-up guard runs before the records
        return float(values.min() if self.low else values.max())

    def particles(self, f):
        return self._of(f.psi)

    def band(self, f):
        return self._of(f.lattice_psi[f.sets.active])

    band3d = band  # the 3D band's active nodes

    def gauss_band(self, f):
        return self._of(f.cloud_psi[f.sets.active])

    def grid(self, f):
        return self._of(f.field)

    grid3d = grid


class WallGap(Probe):
    name = "wall_gap"
    long_name = "smallest distance of psi >= 0.5 to a wall"

    def particles(self, f):
        solid = f.psi >= 0.5
        return float(f.wall_distance[solid].min()) if solid.any() else math.nan

    band = gauss_band = particles  # psi read from the band onto the domain particles

    def grid(self, f):
        points = _grid_contour_points(f)
        if len(points) == 0:
            return math.nan
        x_min, x_max, y_min, y_max = f.grid.bounds
        x, y = points[:, 0], points[:, 1]
        return float(np.minimum(np.minimum(x - x_min, x_max - x),
                                np.minimum(y - y_min, y_max - y)).min())


def _grid_contour_points(f) -> np.ndarray:
    """The psi = 0.5 contour's vertices on the cells (computed once a record)."""
    if "contour_points" not in f.cache:
        lines = isocontour(f.field, f.grid.x, f.grid.y, 0.5) \
            if np.all(np.isfinite(f.field)) else []
        f.cache["contour_points"] = np.concatenate(lines) if lines else np.empty((0, 2))
    return f.cache["contour_points"]


class TipRays(Probe):
    """The tip distance of each arm of one seed: the last psi = 0.5 crossing along
    ``theta0 + 2 pi k / mode`` from ``centre`` (particles and band: meshfree interpolation
    along rays, Eq. 34; grid: along grid rays); none without a centre. The result also gets
    ``tip_distance`` (the largest over the arms) and ``tip_velocity``."""

    name = "tip_distance_arm"
    long_name = "tip distance along theta0 + 2 pi k / mode"
    dims = ("arm",)

    def __init__(self, centre, theta0: float, mode: int):
        self.centre, self.theta0, self.mode = centre, theta0, mode
        self._rays = None  # the rays' interpolants, built at the first record

    def _tips(self, points, spacing, domain, psi):
        if self.centre is None:
            return np.full(0, math.nan)
        if self._rays is None:
            self._rays = RayProbe(domain, points, spacing, self.centre, self.theta0,
                                  self.mode)
        return self._rays.tips(psi)

    def particles(self, f):
        return self._tips(f.x, f.spacing, f.domain, f.psi)

    def band(self, f):
        return self._tips(f.lattice_x, f.lattice.spacing, f.domain, f.lattice_psi)

    def gauss_band(self, f):
        n = f.cloud.n
        return self._tips(f.cloud.x[:n], f.cloud.spacing, f.domain, f.cloud_psi[:n])

    def grid(self, f):
        if self.centre is None or not np.all(np.isfinite(f.field)):
            return np.full(self.mode, math.nan)
        return tip_distance_grid(f.field, f.grid.x, f.grid.y, self.centre, self.theta0,
                                 self.mode)[1]

    def variables(self, values, t):
        arms = np.array(values) if len(values) else np.zeros((0, 0))
        tip = np.nanmax(arms, axis=1) if arms.size and np.isfinite(arms).any() else \
            np.full(len(t), np.nan)
        velocity = np.gradient(tip, t) if len(t) > 1 and np.isfinite(tip).all() else \
            np.full(len(t), np.nan)
        return {
            self.name: (("time", "arm"), arms, {"long_name": self.long_name, **UNIT}),
            "tip_distance": ("time", tip, {"long_name": "largest tip distance from the seed "
                                                        "centre over the arms", **UNIT}),
            "tip_velocity": ("time", velocity, {"long_name": "d tip_distance / dt", **UNIT}),
        }


# --------------------------------------------------------------------------- the band


def band_probes(latent_name: str, heat_name: str, phase_name: str = "psi = 0.5 isocontour"):
    """The band's own records: its size, rebuilds, margin and the latent heat's two sides
    (``latent_name``, ``heat_name``: the model's long names)."""
    def size(f):
        return len(f.sets.active)

    def rebuilds(f):
        return f.rebuilds

    def released(f):
        return f.stepper.latent_released

    def gained(f):
        return f.heat_gained()

    return [
        Series("band_particles", "active narrow-band nodes", dtype=np.int64,
               band=size, gauss_band=size, band3d=size),
        Series("band_rebuilds", "band rebuilds so far (cumulative)", dtype=np.int64,
               band=rebuilds, gauss_band=rebuilds, band3d=rebuilds),
        Series("band_margin", f"smallest distance from the {phase_name} to the band's edge",
               band=lambda f: band_margin(f.lattice, f.phase, f.sets),
               gauss_band=lambda f: band_marks.band_margin(
                   f.cloud, phase_of(f.cloud_psi, f.params.name), f.marks, f.pairs),
               band3d=lambda f: band3d.band_margin3(f.lattice, f.phase, f.sets)),
        Series("latent_released", latent_name, band=released, gauss_band=released,
               band3d=released),
        Series("heat_gained", heat_name, band=gained, gauss_band=gained, band3d=gained),
    ]


# --------------------------------------------------------------------------- final outputs


def lattice_axes(lattice) -> tuple[np.ndarray, np.ndarray]:
    """The lattice's node coordinates along x and y."""
    return (lattice.origin[0] + lattice.spacing * np.arange(lattice.nx),
            lattice.origin[1] + lattice.spacing * np.arange(lattice.ny))


class Contour(Probe):
    """The psi = 0.5 isocontour of the last good state (vertices, NaN rows between lines):
    particles and cells interpolated onto a grid of half their spacing, the band's lattice
    as it is."""

    def particles(self, f):
        return final_contour(f.x, f.psi, f.domain, f.spacing)

    def band(self, f):
        grid_x, grid_y = lattice_axes(f.lattice)
        return contour_lines(isocontour(f.lattice_psi.reshape(f.lattice.ny, f.lattice.nx),
                                        grid_x, grid_y))

    def gauss_band(self, f):
        """The Gauss points as particles, on a grid of their mean spacing: the active ones
        and the solid (the liquid beyond the band reads 0 as outside the points' hull)."""
        n = f.cloud.n
        keep = f.cloud_psi[:n] >= 0.5
        keep[f.sets.active] = True
        return final_contour(f.cloud.x[:n][keep], f.cloud_psi[:n][keep], f.domain,
                             2.0 * f.cloud.spacing)

    def grid(self, f):
        return final_contour(f.x, f.psi, f.domain, f.grid.dx)


def arms(f, contour: np.ndarray, centre) -> int:
    """The arms of the seed at ``centre`` counted on the final contour (the grid: on its
    cells' own contour); -1 without a seed."""
    if centre is None:
        return -1
    if f.kind == "grid":
        points = _grid_contour_points(f)
        return int(arm_count(points, tuple(centre))) if len(points) else 0
    finite = contour[np.isfinite(contour[:, 0])]
    return int(arm_count(finite, tuple(centre))) if len(contour) else -1


def zero_contour(values: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The phi = 0 lines of a grid field as vertices, NaN rows between lines, longest first
    (PFHub benchmark 3's contour; contourpy orders each line's vertices along it)."""
    return contour_lines(sorted(isocontour(values, x, y, 0.0), key=len, reverse=True))


class ZeroContour(Probe):
    """The final phi = 0 contour, longest line first, inside the box ``[0, length]^2``."""

    def __init__(self, length: float):
        self.length = length

    def particles(self, f):
        (x0, y0), (x1, y1) = f.domain.bbox
        grid_x = np.arange(x0, x1 + 1e-12, 0.5 * f.spacing)
        grid_y = np.arange(y0, y1 + 1e-12, 0.5 * f.spacing)
        values = scattered_on_grid(f.x, f.psi, grid_x, grid_y)
        return zero_contour(np.nan_to_num(values, nan=-1.0), grid_x, grid_y)  # outside: liquid

    def band(self, f):
        grid_x, grid_y = lattice_axes(f.lattice)
        keep_x = (grid_x > -1e-9) & (grid_x < self.length + 1e-9)
        keep_y = (grid_y > -1e-9) & (grid_y < self.length + 1e-9)
        phi = f.lattice_psi.reshape(f.lattice.ny, f.lattice.nx)
        return zero_contour(phi[np.ix_(keep_y, keep_x)], grid_x[keep_x], grid_y[keep_y])

    def grid(self, f):
        return zero_contour(f.field, f.grid.x, f.grid.y)
