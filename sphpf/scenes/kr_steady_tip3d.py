"""Scene ``kr_steady_tip`` in 3D: a Karma-Rappel crystal grown from a spherical seed at the
corner of the octant (``geometry=octant``; its three faces at the origin are symmetry
planes), on the 3D finite-difference baseline (``solver=fd``, ``solver.laplacian`` 7 or 19,
:mod:`sphpf.steppers.grid3d`), the grid number beside every 3D claim (issue 30, item 3), or
on the octant's lattice particles (``solver=sph_pfm particles=lattice``, every particle
stepped: :mod:`sphpf.solvers.sph_pfm3d` through :mod:`sphpf.steppers.particles`).

The case is the 2D scene's (:mod:`sphpf.scenes.kr_steady_tip`) with the cubic anisotropy
(KR1c) of :mod:`sphpf.models.karma_rappel`: a seed ``phi = tanh((R - |x|) / (sqrt 2 W0))``
of radius ``scene.radius`` centred on the corner, ``U = model.undercooling`` everywhere,
cells of ``particles.spacing`` (null: 0.8 W0), to ``t_end`` (null: 2000 tau0). The crystal's
[100] axes lie on the octant's edges (``model.theta0`` = 0 only: the faces at the origin
are then its mirror planes).

Recorded every ``scene.record_interval`` tau0: the tip along the x axis (y = z = 0, the
last crossing of phi = 0, ``tip_phi0``, and of phi = 0.5, ``tip_phi05``; phi on the axis
from the cells beside it by the even wall formula ``(9 phi_1 - phi_2) / 8`` in y and z),
the solid volume ``int (phi + 1) / 2 dV``, its fraction, phi's extremes; after the run
``tip_velocity`` (the slope of the tip positions over the last ``scene.velocity_window``
tau0, as in 2D); every record the tip's radius (``tip_radius``, :class:`TipRadius`: the
parabola fit to the symmetry plane's phi = 0 contour within ``scene.fit_depth`` W0); after
the run :func:`steady_tip`'s V, its change, rho, P and sigma*. On particles the axis and
the plane z = 0 hold particles: the tip and the radius read them directly.

On the 3D band (``narrow_band=fine_heat`` or ``on``, ``solver=sph_pfm particles=lattice``:
:mod:`sphpf.steppers.band3d`) phi lives on band nodes of ``narrow_band.spacing`` (null:
0.8 W0), U on the domain particles of ``particles.spacing`` (null: twice the band's); the
tip, the radius and the volume read the band's key grid (its nodes lie on the axis and the
plane), and the band's own records are kept, and at the end ``phi_fine``: the band's last
phi on its key grid, cropped to the crystal (the figure's isosurface, ``python -m
sphpf.export``'s ``phi_fine.vti``). Every 3D run also records ``tip_radius_wide``, the fit
within 2.5 ``scene.fit_depth``, and ``tip_radius_curvature``, the tip's own radius of
curvature (:class:`TipCurvature`: the contour's bend over its last tenth of a W0, where a
fitted parabola reads the shape behind the tip too).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import xarray as xr

from sphpf import ConfigError
from sphpf.config import check_particle_count, fail, keyed
from sphpf.diagnostics import axis_tip_curvature_radius, isocontour, tip_parabola
from sphpf.discretization.components import build_domain
from sphpf.driver import probes as P
from sphpf.driver.run import run_scene
from sphpf.geometry import dimension
from sphpf.geometry.domain import check_size
from sphpf.scenes import kr_steady_tip, seed3d
from sphpf.scenes.kr_steady_tip import DEFAULT_T_END, window_velocity
from sphpf.scenes.pfhub_bm3 import NAMES, AxisTip, SolidArea, model_params
from sphpf.scenes.samplers3d import cloud_grid_rows, grid_axis
from sphpf.steppers import Problem, build
from sphpf.steppers.band3d import check_band3d
from sphpf.steppers.band_keys import band_kernel, check_band_keys, check_half_width
from sphpf.steppers.particles import check_3d

GRID_SPACING_PER_W0 = 0.8  # particles.spacing null: the FD cells, in W0
# bytes a cell holds: phi, U, their next values, W^2, A (3), the ones of lap U (padded
# float64), its centre and volume, and the copies of the last good state and the result
GRID_BYTES_PER_CELL = 240
# the 3D band (narrow_band on): its nodes and the domain particles' lattice, when null
BAND_SPACING_PER_W0 = 0.8
HEAT_OVER_BAND = 2
# bytes a key-grid node holds: phi, U on the band, W^2 and A (4), its volume, the kept phi,
# its transfer row's slot and the index-set masks (the active set's arrays are a band's)
BAND_BYTES_PER_NODE = 96
# the second tip radius reads this many fit depths: the 3D tip is no paraboloid of
# revolution, so rho depends on the depth fitted, and two depths show by how much
WIDE_FIT = 2.5
# phi of the band's key grid at the end is kept within this many nodes of the crystal
# (phi > -1 + FINE_TOL): the figure's isosurface and the VTK export at the band's spacing
FINE_MARGIN, FINE_TOL = 4, 1e-3


def validate_any(config) -> None:
    """The 2D scene's checks on a 2D geometry, this module's on a 3D one."""
    if dimension(config.geometry.name) == 3:
        validate(config)
    else:
        kr_steady_tip.validate(config)


def run_any(config, checkpoints=None) -> xr.Dataset:
    """The 2D scene's run on a 2D geometry, this module's on a 3D one."""
    if dimension(config.geometry.name) == 3:
        return run(config, checkpoints)
    return kr_steady_tip.run(config, checkpoints)


def validate(config) -> None:
    """The 3D case's keys (module docstring), each refusal naming its key."""
    if config.geometry.name != "octant":
        fail("geometry", config.geometry.name, "octant for scene=kr_steady_tip in 3D (the "
             "seed sits on the corner of its three symmetry planes)")
    gauss = config.narrow_band.enabled and config.narrow_band.refinement == "gauss"
    # the Gauss band's particles=mesh is its own key's check (check_band_keys)
    if config.solver.name == "sph_pfm" and not gauss and \
            config.particles.distribution != "lattice":
        fail("particles", config.particles.distribution, "lattice for scene=kr_steady_tip "
             "on 3D particles (the tip's radius reads the plane z = 0's particles as a grid)")
    if config.model.name != "karma_rappel":
        fail("model", config.model.name, "karma_rappel (model=karma_rappel_1998)")
    model_params(config)
    if config.narrow_band.enabled:  # the 3D band's own refusals before the 2D band's keys
        check_band3d(config, model_params(config))
        check_band_keys(config, " (W0)")
    if config.model.mode != 4:
        fail("model.mode", config.model.mode, "4 in 3D (the cubic anisotropy, KR1c)")
    if config.model.theta0 != 0.0:
        fail("model.theta0", config.model.theta0, "0 in the octant (its faces at the origin "
             "are the crystal's mirror planes only then)")
    if config.solver.name == "sph_pfm" and not gauss:  # the Gauss band's particles: U only
        check_3d(config, model_params(config), build_domain(config))
    if config.narrow_band.enabled and not gauss:
        check_band_spacings(config)
    scene = config.scene
    if not 0 < scene.dt_safety <= 1:
        fail("scene.dt_safety", scene.dt_safety, "in (0, 1]")
    across = min(extents(config).values())
    if not (isinstance(scene.radius, (int, float)) and 0 < scene.radius < 0.5 * across):
        fail("scene.radius", scene.radius,
             f"in (0, half the octant's shortest edge = {0.5 * across:g})")
    kr_steady_tip.check_records(config)
    if config.solver.name == "fd":
        check_cells(config)


def extents(config) -> dict:
    """The octant's edges by key: ``geometry.length`` along x, ``geometry.width`` (null:
    the length) along y and z."""
    geometry = config.geometry
    width = getattr(geometry, "width", None)
    return {"geometry.length": geometry.length,
            "geometry.width": geometry.length if width is None else width}


def check_cells(config) -> None:
    """A spacing too coarse for the octant, or cells that would not fit in memory, refused
    naming ``particles.spacing`` (or what its null follows)."""
    domain = build_domain(config)
    spacing = spacing_of(config)
    key = "particles.spacing" if config.particles.spacing is not None else \
        f"particles.spacing (null: {GRID_SPACING_PER_W0:g} model.W0)"
    try:
        check_size(domain, spacing, "size")
    except ConfigError as err:
        raise keyed(err, {"size": key}) from err
    check_particle_count(domain.area / spacing**3, key, spacing, GRID_BYTES_PER_CELL)


def spacing_of(config) -> float:
    """``particles.spacing``, or 0.8 W0 when it is null (with the band: twice the band's)."""
    if config.particles.spacing is not None:
        return config.particles.spacing
    if config.narrow_band.enabled:
        return HEAT_OVER_BAND * band_spacing_of(config)
    return GRID_SPACING_PER_W0 * config.model.W0


def band_spacing_of(config) -> float:
    """``narrow_band.spacing``, or 0.8 W0 when it is null."""
    return config.narrow_band.spacing or BAND_SPACING_PER_W0 * config.model.W0


def check_band_spacings(config) -> None:
    """The band's lattice on the octant (edges whole numbers of band spacings), the domain
    particles' lattice a whole multiple of it, the key grid's memory and a half width wider
    than the rebuild margin plus a stencil radius, refused naming the key."""
    band_spacing, spacing = band_spacing_of(config), spacing_of(config)
    for key, value in (("narrow_band.spacing", band_spacing), ("particles.spacing", spacing)):
        for edge_key, edge in extents(config).items():
            if abs(edge / value - round(edge / value)) > 1e-9 * edge / value:
                fail(key, value, f"a whole fraction of {edge_key} = {edge:g} on the 3D band "
                     "(a lattice node on every wall)")
    ratio = spacing / band_spacing
    if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * ratio:
        fail("particles.spacing", spacing, f"a whole multiple of narrow_band.spacing = "
             f"{band_spacing:g} on the 3D band (the trilinear rows between the lattices)")
    check_particle_count(build_domain(config).area / band_spacing**3, "narrow_band.spacing",
                         band_spacing, BAND_BYTES_PER_NODE)
    check_half_width(config.narrow_band, band_kernel(config).h * band_spacing,
                     model_params(config).interface_width)


def problem(config) -> Problem:
    params = model_params(config)
    radius = config.scene.radius

    def initial(domain, points):
        r = np.linalg.norm(points, axis=1)
        return np.tanh((radius - r) / (math.sqrt(2.0) * params.W0)), None, params.undercooling

    return Problem(params, spacing_of(config), DEFAULT_T_END, initial,
                   band_spacing_of(config) if config.narrow_band.enabled else None)


class PlaneZ0:
    """phi on the symmetry plane z = 0 as ``(plane[y, x], x, y)``, per stepper kind: the
    grid's from the two cell layers beside it by the wall formula ``(9 phi_1 - phi_2) / 8``
    (its rows half a cell off y = 0 and on), the lattice particles' and the 3D band's key
    grid's from their nodes on it (its first row on y = 0)."""

    def __init__(self):
        self._particles = None  # the plane z = 0's particles and their grid indices
        self._cloud_rows = None  # the Gauss band's rows at the plane's grid

    def grid3d(self, f):
        phi = f.field  # [z, y, x]
        return (9.0 * phi[0] - phi[1]) / 8.0, f.grid.axis(0), f.grid.axis(1)

    def particles(self, f):
        if self._particles is None:
            on_plane = np.flatnonzero(np.abs(f.x[:, 2]) < 1e-6 * f.spacing)
            i, j = (np.round(f.x[on_plane, k] / f.spacing).astype(int) for k in (0, 1))
            i, j = i - i.min(), j - j.min()
            x = f.x[on_plane, 0].min() + np.arange(i.max() + 1) * f.spacing
            y = f.x[on_plane, 1].min() + np.arange(j.max() + 1) * f.spacing
            self._particles = (on_plane, j, i, x, y)
        on_plane, j, i, x, y = self._particles
        plane = np.full((len(y), len(x)), np.nan)
        plane[j, i] = f.psi[on_plane]
        return plane, x, y

    def gauss_band(self, f):
        """The Gauss band's cloud on the plane's grid of its mean spacing (MLS-S4 rows over
        its points and mirror ghosts, built once: :func:`sphpf.scenes.samplers3d.
        cloud_grid_rows`)."""
        if self._cloud_rows is None:
            lower, upper = (np.asarray(corner, dtype=float) for corner in f.domain.bbox)
            x, y = (grid_axis(lower[k], upper[k], f.cloud.spacing) for k in (0, 1))
            self._cloud_rows = (cloud_grid_rows(f.cloud, [x, y, lower[2:]]), x, y)
        rows, x, y = self._cloud_rows
        return (rows @ f.cloud_psi).reshape(len(x), len(y)).T, x, y

    def band3d(self, f):
        lattice, pad = f.lattice, f.lattice.pad
        cx, cy = lattice.cells[0], lattice.cells[1]
        plane = f.lattice_psi.reshape(lattice.shape)[pad, pad:pad + cy + 1, pad:pad + cx + 1]
        x = lattice.spacing * np.arange(cx + 1) + lattice.origin[0] + pad * lattice.spacing
        y = lattice.spacing * np.arange(cy + 1) + lattice.origin[1] + pad * lattice.spacing
        return plane, x, y


class OnPlaneZ0(P.Probe):
    """A probe of phi on the plane z = 0 (:class:`PlaneZ0`) on the grid, the lattice
    particles and the band, through the ``measure(kind, f)`` its subclass defines."""

    def grid3d(self, f):
        return self.measure("grid3d", f)

    def particles(self, f):
        return self.measure("particles", f)

    def band3d(self, f):
        return self.measure("band3d", f)

    def gauss_band(self, f):
        return self.measure("gauss_band", f)


class TipRadius(OnPlaneZ0):
    """The tip's radius: the parabola ``x = x0 - y^2 / (2 rho)`` fitted
    (:func:`sphpf.diagnostics.tip_parabola`, as in 2D) to the phi = 0 contour of the
    symmetry plane z = 0 (:class:`PlaneZ0`) within ``depth`` W0 of the tip, mirrored across
    y = 0 so the contour crosses the axis (a row on y = 0 once). The cubic crystal's [100]
    tip is symmetric under y <-> z, so its cross-sections in the planes z = 0 and y = 0 are
    the same and this is the paraboloid's radius along both."""

    units = "W0"

    def __init__(self, depth: float, name: str = "tip_radius"):
        self.depth, self.name = depth, name
        self.long_name = (f"tip radius of the parabola fit to the phi = 0 contour of the "
                          f"plane z = 0 within {depth:g} W0 of the tip")
        self._tip = AxisTip("tip_phi0", 0.0, math.inf)  # the tip on the x axis, as recorded
        self._plane = PlaneZ0()

    def measure(self, kind: str, f) -> float:
        tip = getattr(self._tip, kind)(f)
        if not math.isfinite(tip):
            return math.nan
        plane, x, y = getattr(self._plane, kind)(f)
        # the mirror image across y = 0; a row on the axis appears once
        image, image_y = (plane[::-1], -y[::-1]) if y[0] > 0 else (plane[:0:-1], -y[:0:-1])
        lines = isocontour(np.vstack([image, plane]), x, np.concatenate([image_y, y]), 0.0)
        return tip_parabola(lines, 0.0, tip, self.depth)[0]


class TipCurvature(OnPlaneZ0):
    """The tip's own radius of curvature on the plane z = 0 (:class:`PlaneZ0`), from its
    three rows nearest the axis (:func:`sphpf.diagnostics.axis_tip_curvature_radius`: the
    contour's bend over its last tenth of a W0). A fourfold axis's two principal curvatures
    are equal, so one plane gives both."""

    name, units = "tip_radius_curvature", "W0"
    long_name = "the tip's own radius of curvature (the phi = 0 contour's bend at the axis)"

    def __init__(self):
        self._plane = PlaneZ0()

    def measure(self, kind: str, f) -> float:
        plane, x, y = getattr(self._plane, kind)(f)
        return axis_tip_curvature_radius(list(plane[:3]), x, tuple(y[:3]))


def probes(config) -> list:
    """The tips along the x axis and the tip's radius, the solid volume and its fraction,
    phi's extremes; on the band its own records (size, rebuilds, margin, latent heat)."""
    length = config.geometry.length
    chosen = [SolidArea(), SolidArea(build_domain(config).area),
              *(AxisTip(key, level, length) for key, level in
                (("tip_phi0", 0.0), ("tip_phi05", 0.5))), TipRadius(config.scene.fit_depth),
              TipRadius(WIDE_FIT * config.scene.fit_depth, "tip_radius_wide"), TipCurvature(),
              P.PhaseExtreme("phi_min", low=True), P.PhaseExtreme("phi_max", low=False)]
    if config.narrow_band.enabled:
        chosen += P.band_probes("1/2 sum_b V_b dphi_b (the band's latent heat released)",
                                "sum_d V_d (U_d - U_d^0) on the domain particles",
                                "phi = 0 isosurface")
    return chosen


def steady_tip(t, velocity, radius, window: float, params) -> dict:
    """The run's steady tip: V at the end and its change over the last tenth of the run, the
    last window's mean tip radius rho, the Peclet number ``P = rho V / (2 D)`` and the
    selection constant ``sigma* = 2 D d0 / (rho^2 V)`` (Karma & Rappel, PRL 77, 4050, 1996,
    Table I at Delta = 0.45: P = 0.312, sigma* = 0.063 from their phase field)."""
    final = float(velocity[-1])
    earlier = float(np.interp(t[0] + 0.9 * (t[-1] - t[0]), t, velocity))
    last = t >= t[-1] - window
    rho = float(np.nanmean(radius[last])) if np.isfinite(radius[last]).any() else math.nan
    diffusivity, d0 = params.diffusivity, params.capillary_length
    return {
        "steady_velocity": (final, "V over the last velocity window", "W0 / tau0"),
        "steady_velocity_change": ((final - earlier) / final,
                                   "(V(end) - V(0.9 of the run)) / V(end)", "1"),
        "steady_tip_radius": (rho, "mean tip radius over the last velocity window", "W0"),
        "steady_peclet": (rho * final / (2.0 * diffusivity),
                          "rho V / (2 D) (Karma & Rappel 1996 at Delta 0.45: 0.312)", "1"),
        "steady_sigma": (2.0 * diffusivity * d0 / (rho**2 * final),
                         "2 D d0 / (rho^2 V) (Karma & Rappel 1996 at Delta 0.45: 0.063)", "1"),
    }


def fine_phi(stepper) -> dict:
    """The band's last phi on its key grid (nodes on the octant's planes, the band's
    spacing) as ``phi_fine[fine_x, fine_y, fine_z]`` (float32), cropped to the crystal
    and :data:`FINE_MARGIN` nodes around it: the result's particles hold phi at the heat
    particles' coarser spacing only."""
    lattice, pad = stepper.lattice, stepper.lattice.pad
    cx, cy, cz = lattice.cells
    field = stepper.fields().lattice_psi.reshape(lattice.shape)  # [z, y, x] with the pad
    field = field[pad:pad + cz + 1, pad:pad + cy + 1, pad:pad + cx + 1].transpose(2, 1, 0)
    solid = field > -1.0 + FINE_TOL
    ends = [min(n, int(np.flatnonzero(solid.any(axis=tuple(a for a in range(3) if a != k)))
                       .max(initial=0)) + 1 + FINE_MARGIN) for k, n in enumerate(field.shape)]
    field = field[:ends[0], :ends[1], :ends[2]].astype(np.float32)
    spacing = lattice.spacing
    coords = {f"fine_{a}": (f"fine_{a}", spacing * np.arange(n), {"units": "W0"})
              for a, n in zip("xyz", field.shape, strict=True)}
    return {"phi_fine": xr.DataArray(field, dims=("fine_x", "fine_y", "fine_z"),
                                     coords=coords,
                                     attrs={"long_name": "phi at the end on the band's key "
                                            "grid (cropped to the crystal)", "units": "1"})}


def run(config, checkpoints=None) -> xr.Dataset:
    """The 3D case's run (module docstring)."""
    scene = config.scene
    resume = checkpoints.resume[0] if checkpoints is not None and checkpoints.resume else None
    stepper = build(config, problem(config), config.narrow_band.enabled, resume)
    output = dataclasses.replace(config.output,
                                 every=max(1, round(scene.record_interval / stepper.dt)))
    ds, _ = run_scene(config, stepper, probes(config), DEFAULT_T_END, checkpoints,
                      names=NAMES, headline=("tip_phi0", "solid_fraction"), snapshots=False,
                      output=output)
    ds = ds.assign_coords(z=("node", stepper.x[:, 2], {"long_name": "z", "units": "1"}))
    ds["solid_area"].attrs["long_name"] = "integral of (phi + 1) / 2 over the octant (volume)"
    t = ds["t"].values
    velocity = window_velocity(t, ds["tip_phi0"].values, scene.velocity_window)
    ds["tip_velocity"] = ("time", velocity,
                          {"long_name": f"tip velocity along x: slope over the last "
                                        f"{scene.velocity_window:g} tau0", "units": "W0 / tau0"})
    for name, (value, long_name, units) in steady_tip(t, velocity, ds["tip_radius"].values,
                                                       scene.velocity_window,
                                                       stepper.params).items():
        ds[name] = ((), value, {"long_name": long_name, "units": units})
    if stepper.kind == "gauss_band":
        ds = seed3d.gauss_band_extras(ds, stepper, config, "W0")
    elif config.narrow_band.enabled:
        ds = ds.assign(fine_phi(stepper))
    ds.attrs.update({"coupling_lambda": float(stepper.params.coupling),
                     "capillary_length": float(stepper.params.capillary_length)})
    return ds
