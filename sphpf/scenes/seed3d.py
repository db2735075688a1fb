"""Scene ``seed`` in 3D: Kobayashi's dendrite (:mod:`sphpf.models.kobayashi`, Eq. 26 cubic
in 3D, Eq. 29 in divergence form) grown from a sphere of ``scene.radius`` on the 3D
finite-difference grid (``solver=fd``, ``solver.laplacian`` 7 or 19,
:mod:`sphpf.steppers.grid3d`), on every lattice particle (``solver=sph_pfm
particles=lattice narrow_band=off``: :mod:`sphpf.solvers.sph_pfm3d` through
:mod:`sphpf.steppers.particles`) or on the 3D band (``narrow_band=fine_heat`` or ``on``:
psi, and with ``fine_heat`` T too, on band nodes of ``narrow_band.spacing`` (null: half
``particles.spacing``), T on the lattice particles of ``particles.spacing`` (null: 2 x 2
eps_bar), :mod:`sphpf.steppers.band3d`; the conductivities equal) or on the Gauss points of
the tetrahedra of ``particles=mesh`` (``narrow_band=gauss``: :mod:`sphpf.steppers.
gauss_band3d`, T on the mesh's vertices): at the corner of
``geometry=octant`` (its three faces at the origin are symmetry planes: an eighth of the
crystal) or in ``geometry=box`` (at its centre, or ``scene.centre``). The 2D scene
(:mod:`sphpf.scenes.dendrite`) runs on a 2D geometry; :func:`validate_any` and
:func:`run_any` dispatch on the geometry's dimension.

The keys are the 2D scene's: psi sharp (``scene.width`` 0) or ``(1 - tanh(d / width)) / 2``
of the distance ``d`` to the sphere, T at ``1 - undercooling``, cells or particles of
``particles.spacing`` (null: 2 eps_bar, the paper's 0.02; the particles' lattice a node on
every wall: the box's edges whole numbers of it), to ``t_end`` (null: 0.2). The
crystal is turned by ``model.theta0`` about z (:func:`sphpf.solvers.fd3d.crystal_rotation`):
any angle in the box; 0 or 45 degrees in the octant, the two turns for which the octant's
faces are mirror planes of the cubic crystal ({100} at 0, {110} and (001) at 45).

Recorded every ``output.every`` steps: the tips along rays from the seed's centre, each the
last psi = 0.5 crossing of the cells' triquadratic interpolation
(:func:`sphpf.scenes.samplers3d.padded_grid_sampler`: on a symmetry plane the even wall
value, as ``kr_steady_tip`` in 3D reads its axis; the particles' and the band's nodes, which
lie on the walls, by :func:`~sphpf.scenes.samplers3d.node_grid_sampler`; the Gauss band's
cloud by MLS-S4 rows over its points and mirror ghosts,
:func:`~sphpf.scenes.samplers3d.cloud_ray`) sampled every spacing / 4: ``tip_x``, ``tip_y``,
``tip_z`` along the lab axes, ``tip_100``, ``tip_110``, ``tip_111`` along the crystal's
[100], [110] and [111] (in the lab: the rotation's transpose of them; at theta0 = 45 in the
octant [110] is the lab's y axis); ``solid_fraction`` and ``solid_volume`` (psi clipped to
[0, 1]; the octant's volume is an eighth of the crystal's), ``wall_gap`` (the smallest
distance of a psi >= 0.5 cell centre to a wall: the octant's three far faces, the box's six),
``psi_min``, ``psi_max``; after the run ``tip_velocity`` (d tip_100 / dt) and the final
state (its VTU by ``python -m sphpf.export``, the figure ``crystal_3d.png``,
:mod:`sphpf.plots.crystal3d`); on the band its own records too (size, rebuilds, margin,
the latent heat's two sides).
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from sphpf import ConfigError
from sphpf.config import check_particle_count, fail, keyed
from sphpf.diagnostics import last_crossing
from sphpf.discretization.components import build_domain
from sphpf.driver import probes as P
from sphpf.driver.run import run_scene
from sphpf.geometry import dimension
from sphpf.geometry.domain import check_size
from sphpf.scenes import dendrite
from sphpf.scenes.samplers3d import (
    band_sampler,
    cloud_on_grid,
    cloud_ray,
    lattice_sampler,
    padded_grid_sampler,
    ray_tip_3d,
)
from sphpf.scenes.seeding import phase_profile
from sphpf.solvers import fd3d
from sphpf.solvers.band import phase_of
from sphpf.steppers import Problem, build
from sphpf.steppers.band3d import check_band3d
from sphpf.steppers.band_keys import check_band_keys
from sphpf.steppers.particles import check_3d

GEOMETRIES = ("octant", "box")
#: the Gauss band's final psi on a grid of this many of the cloud's mean spacings
FINE_STRIDE = 2.0
#: the 3D solvers of the scene: the FD grid's cells, every lattice particle stepped
SOLVERS = ("fd", "sph_pfm")
#: the crystal turns about z (degrees) for which the octant's faces are its mirror planes
OCTANT_THETA0 = (0.0, 45.0)
# bytes a cell holds: psi, T, their next values, eps^2, the flux (3), k, the ones of the
# Karma-Rappel step (padded float64), its centre and volume, the copies of the last good
# state and the result
GRID_BYTES_PER_CELL = 250
#: the rays of the records: name, long name, direction in the crystal's frame (crystal) or
#: the lab's (lab)
RAYS = (("tip_x", "along the x axis", "lab", (1.0, 0.0, 0.0)),
        ("tip_y", "along the y axis", "lab", (0.0, 1.0, 0.0)),
        ("tip_z", "along the z axis", "lab", (0.0, 0.0, 1.0)),
        ("tip_100", "along the crystal's [100]", "crystal", (1.0, 0.0, 0.0)),
        ("tip_110", "along the crystal's [110]", "crystal", (1.0, 1.0, 0.0)),
        ("tip_111", "along the crystal's [111]", "crystal", (1.0, 1.0, 1.0)))



def validate_any(config) -> None:
    """The 2D scene's checks on a 2D geometry, this module's on a 3D one."""
    if dimension(config.geometry.name) == 3:
        validate(config)
    else:
        dendrite.validate(config)


def run_any(config, checkpoints=None) -> xr.Dataset:
    """The 2D scene's run on a 2D geometry, this module's on a 3D one."""
    if dimension(config.geometry.name) == 3:
        return run(config, checkpoints)
    return dendrite.run(config, checkpoints)


def validate(config) -> None:
    """The 3D case's keys (module docstring), each refusal naming its key."""
    if config.geometry.name not in GEOMETRIES:
        fail("geometry", config.geometry.name, f"one of {list(GEOMETRIES)} for scene=seed in "
             "3D (walls on the grid's faces)")
    if config.solver.name not in SOLVERS:
        fail("solver", config.solver.name, f"one of {list(SOLVERS)} for scene=seed in 3D "
             "(the FD grid, the lattice particles)")
    if config.model.name != "kobayashi":
        fail("model", config.model.name, "kobayashi for scene=seed")
    params = dendrite.model_params(config)
    band = config.narrow_band.enabled
    gauss = band and config.narrow_band.refinement == "gauss"
    if band:  # the 3D band's own refusals before the 2D band's keys (as kr_steady_tip's)
        check_band_keys(config)
        check_band3d(config, params)
        dendrite.validate_band(config)
    particles = config.solver.name == "sph_pfm"
    # the Gauss band's particles=mesh is its own key's check (check_band_keys)
    if particles and not gauss and config.particles.distribution != "lattice":
        fail("particles", config.particles.distribution, "lattice for scene=seed on 3D "
             "particles (the tips read the particles as a node lattice)")
    if particles and not gauss:  # the Gauss band's particles carry T only
        check_3d(config, params, build_domain(config))
    if params.mode != 4:
        fail("model.mode", config.model.mode, "4 in 3D (the cubic anisotropy, Eq. 26 in 3D)")
    scene = config.scene
    if config.geometry.name == "octant":
        if config.model.theta0 not in OCTANT_THETA0:
            fail("model.theta0", config.model.theta0, f"one of {list(OCTANT_THETA0)} degrees "
                 "in the octant (its faces are the crystal's mirror planes only then; any "
                 "angle with geometry=box)")
        if scene.centre is not None:
            fail("scene.centre", scene.centre, "null in the octant (the seed sits on its "
                 "corner, the origin)")
    for key in ("radius", "dt_safety", "width"):
        value = getattr(scene, key)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            fail(f"scene.{key}", value, "a number")
    if not 0 < scene.dt_safety <= 1:
        fail("scene.dt_safety", scene.dt_safety, "in (0, 1]")
    if not scene.width >= 0:
        fail("scene.width", scene.width, ">= 0")
    centre = seed_centre(config)
    lower, upper = bounds(config)
    reach = float(np.min(np.concatenate([centre - lower, upper - centre]))) \
        if config.geometry.name == "box" else float(np.min(upper - lower))
    if not 0 < scene.radius < reach:
        fail("scene.radius", scene.radius, f"in (0, {reach:g}): the seed's distance to the "
             "nearest wall")
    if particles and not gauss:
        check_lattice(config)
        if band:
            check_band_lattice(config)
    elif not particles:
        check_cells(config)  # solver.laplacian: the generic 3D check (7 or 19, 5 and 9 so)


def bounds(config) -> tuple[np.ndarray, np.ndarray]:
    """The domain's box, ``lower`` and ``upper`` corners."""
    lower, upper = build_domain(config).bbox
    return np.array(lower, dtype=float), np.array(upper, dtype=float)


def seed_centre(config) -> np.ndarray:
    """The octant's corner, or ``scene.centre`` (null: the box's centre), refused outside."""
    lower, upper = bounds(config)
    if config.geometry.name == "octant":
        return lower
    if config.scene.centre is None:
        return 0.5 * (lower + upper)
    try:
        centre = np.asarray(config.scene.centre, dtype=float).reshape(3)
    except (TypeError, ValueError):
        fail("scene.centre", config.scene.centre, "null or [x, y, z] in the box")
    if not np.all((lower < centre) & (centre < upper)):
        fail("scene.centre", config.scene.centre, f"inside the box {lower.tolist()} to "
             f"{upper.tolist()}")
    return centre


def check_cells(config) -> None:
    """A spacing too coarse for the domain, or cells that would not fit in memory, refused
    naming ``particles.spacing`` (or what its null follows)."""
    domain = build_domain(config)
    spacing = dendrite.scene_spacing(config)
    key = "particles.spacing" if config.particles.spacing is not None else \
        f"particles.spacing (null: {dendrite.spacing_source(config)})"
    try:
        check_size(domain, spacing, "size")
    except ConfigError as err:
        raise keyed(err, {"size": key}) from err
    check_particle_count(domain.area / spacing**3, key, spacing, GRID_BYTES_PER_CELL)


def check_lattice(config) -> None:
    """The particles' lattice on the box (a node on every wall: its edges whole numbers of
    spacings, which the tips' node grid needs), refused naming ``particles.spacing`` (or
    what its null follows); the discretization checks its memory."""
    spacing = dendrite.scene_spacing(config)
    key = "particles.spacing" if config.particles.spacing is not None else \
        f"particles.spacing (null: {dendrite.spacing_source(config)})"
    lower, upper = bounds(config)
    for edge in upper - lower:
        if abs(edge / spacing - round(edge / spacing)) > 1e-9 * edge / spacing:
            fail(key, spacing, f"a whole fraction of the box's edges {(upper - lower).tolist()} "
                 "on 3D particles (a lattice node on every wall)")


def check_band_lattice(config) -> None:
    """The band's lattice on the box (a node on every wall) with the particles' a whole
    multiple of it (the trilinear rows between them), refused naming the key."""
    band_spacing, spacing = dendrite.band_spacing(config), dendrite.scene_spacing(config)
    lower, upper = bounds(config)
    key = "narrow_band.spacing" if config.narrow_band.spacing else \
        "narrow_band.spacing (null: half particles.spacing)"
    for edge in upper - lower:
        if abs(edge / band_spacing - round(edge / band_spacing)) > 1e-9 * edge / band_spacing:
            fail(key, band_spacing, f"a whole fraction of the box's edges "
                 f"{(upper - lower).tolist()} on the 3D band (a lattice node on every wall)")
    ratio = spacing / band_spacing
    if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * ratio:
        fail("particles.spacing", spacing, f"a whole multiple of narrow_band.spacing = "
             f"{band_spacing:g} on the 3D band (the trilinear rows between the lattices)")


def problem(config) -> Problem:
    """The model, the cells' spacing, the sphere seed (module docstring)."""
    params = dendrite.model_params(config)
    centre, radius, width = seed_centre(config), config.scene.radius, config.scene.width

    def initial(domain, points):
        distance = np.linalg.norm(points - centre, axis=1) - radius
        return phase_profile(distance, width), None, params.T_melt

    return Problem(params, dendrite.scene_spacing(config), dendrite.DEFAULT_T_END, initial,
                   dendrite.band_spacing(config) if config.narrow_band.enabled else None)


def lab_direction(frame: str, direction, rotation: np.ndarray) -> np.ndarray:
    """A ray's unit direction in the lab: a crystal one taken back by ``rotation``'s
    transpose (:func:`sphpf.solvers.fd3d.crystal_rotation` takes lab vectors to it)."""
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    return rotation.T @ d if frame == "crystal" else d


class RayTip(P.Probe):
    """The last psi = 0.5 crossing along ``centre + r direction`` on the 3D grid's cells
    (module docstring)."""

    def __init__(self, name: str, long_name: str, centre: np.ndarray, direction: np.ndarray):
        self.name, self.centre, self.direction = name, centre, direction
        self.long_name = f"tip distance from the seed's centre {long_name}"
        self._cloud_rows = None  # the Gauss band's ray rows (gauss_band)

    def particles(self, f):
        if "sampler" not in f.cache:  # one node grid a record, shared by the rays
            lower, upper = (np.asarray(corner, dtype=float) for corner in f.domain.bbox)
            f.cache["sampler"] = lattice_sampler(f.x, f.psi, lower, f.spacing)
            f.cache["box"] = np.array([lower, upper])
        return ray_tip_3d(f.cache["sampler"], self.centre, self.direction, f.cache["box"],
                          0.25 * f.spacing)

    def band3d(self, f):
        if "sampler" not in f.cache:  # the key grid's nodes, shared by the rays
            f.cache["sampler"], f.cache["box"] = band_sampler(f.lattice, f.lattice_psi)
        return ray_tip_3d(f.cache["sampler"], self.centre, self.direction, f.cache["box"],
                          0.25 * f.lattice.spacing)

    def gauss_band(self, f):
        """MLS-S4 along the ray from the cloud and its mirror ghosts (Eq. 34; the rows
        built at the first record: the cloud's points do not move)."""
        if self._cloud_rows is None:
            box = np.array([np.asarray(corner, dtype=float) for corner in f.domain.bbox])
            self._cloud_rows = cloud_ray(f.cloud, self.centre, self.direction, box)
        r, rows = self._cloud_rows
        return last_crossing(r, rows @ f.cloud_psi) if len(r) > 1 else math.nan

    def grid3d(self, f):
        if "sampler" not in f.cache:  # one padded copy a record, shared by the rays
            lower = np.asarray(f.grid.origin, dtype=float)
            f.cache["sampler"] = padded_grid_sampler(np.pad(f.field, 1, mode="edge"), lower,
                                                     f.grid.dx)
            f.cache["box"] = np.array([lower, lower + np.array(f.grid.shape[::-1]) * f.grid.dx])
        return ray_tip_3d(f.cache["sampler"], self.centre, self.direction, f.cache["box"],
                          0.25 * f.grid.dx)


def wall_gap(octant: bool):
    """The smallest distance of a psi >= 0.5 cell centre to a wall (the octant's far faces)."""

    def measure(f):
        solid = f.field >= 0.5
        if not solid.any():
            return math.nan
        lower = np.asarray(f.grid.origin, dtype=float)
        upper = lower + np.array(f.grid.shape[::-1]) * f.grid.dx
        gap = math.inf
        for axis, array_axis in ((0, 2), (1, 1), (2, 0)):
            centres = f.grid.axis(axis)[np.flatnonzero(solid.any(
                axis=tuple(a for a in range(3) if a != array_axis)))]
            gap = min(gap, float(upper[axis] - centres.max()))
            if not octant:
                gap = min(gap, float(centres.min() - lower[axis]))
        return gap

    return measure


def points_wall_gap(solid: np.ndarray, domain, octant: bool) -> float:
    """:func:`wall_gap` of the nodes ``solid`` (psi >= 0.5): their smallest distance to a
    wall of the domain's box (the octant's far faces)."""
    if not len(solid):
        return math.nan
    lower, upper = (np.asarray(corner, dtype=float) for corner in domain.bbox)
    gap = float(np.min(upper - solid.max(axis=0)))
    return gap if octant else min(gap, float(np.min(solid.min(axis=0) - lower)))


def particle_wall_gap(octant: bool):
    """:func:`points_wall_gap` of the particles."""
    return lambda f: points_wall_gap(f.x[f.psi >= 0.5], f.domain, octant)


def band_wall_gap(octant: bool):
    """:func:`points_wall_gap` of the band's inside key-grid nodes."""
    return lambda f: points_wall_gap(
        f.lattice.points(np.flatnonzero(f.lattice.inside & (f.lattice_psi >= 0.5))),
        f.domain, octant)


def probes(config) -> list:
    """The rays' tips, solid fraction and volume, the wall gap, psi's extremes."""
    centre = seed_centre(config)
    rotation = fd3d.crystal_rotation(dendrite.model_params(config).theta0)
    octant = config.geometry.name == "octant"
    return [*(RayTip(name, long_name, centre, lab_direction(frame, d, rotation))
              for name, long_name, frame, d in RAYS),
            P.SolidFraction(),
            P.Series("solid_volume", "integral of psi clipped to [0, 1]" +
                     (" over the octant (an eighth of the crystal's)" if octant else ""),
                     grid3d=lambda f: float(np.clip(f.field, 0.0, 1.0).sum() * f.grid.dx**3),
                     particles=lambda f: float(np.clip(f.psi, 0.0, 1.0) @ f.volume),
                     band3d=lambda f: float(np.clip(f.lattice_psi, 0.0, 1.0)
                                            @ f.lattice.volume),
                     gauss_band=lambda f: float(np.clip(f.cloud_psi[:f.cloud.n], 0.0, 1.0)
                                                @ f.cloud.volume[:f.cloud.n])),
            P.Series("wall_gap", "smallest distance of a psi >= 0.5 cell centre (or node) to "
                     "a wall" + (" (the octant's far faces)" if octant else ""),
                     grid3d=wall_gap(octant), particles=particle_wall_gap(octant),
                     band3d=band_wall_gap(octant), gauss_band=lambda f: points_wall_gap(
                         f.cloud.x[:f.cloud.n][f.cloud_psi[:f.cloud.n] >= 0.5], f.domain,
                         octant)),
            P.PhaseExtreme("psi_min", low=True), P.PhaseExtreme("psi_max", low=False),
            *(P.band_probes("K sum_b V_b dpsi_b (the band's latent heat released)",
                            "sum_d V_d (T_d - T_d^0) on the domain particles",
                            "psi = 0.5 isosurface") if config.narrow_band.enabled else ())]


def run(config, checkpoints=None) -> xr.Dataset:
    """The 3D case's run (module docstring)."""
    resume = checkpoints.resume[0] if checkpoints is not None and checkpoints.resume else None
    stepper = build(config, problem(config), config.narrow_band.enabled, resume)
    chosen = probes(config)
    ds, _ = run_scene(config, stepper, chosen, dendrite.DEFAULT_T_END, checkpoints,
                      names=dendrite.NAMES, headline=("tip_100", "solid_fraction"),
                      snapshots=False)
    ds = ds.assign_coords(z=("node", stepper.x[:, 2], {"long_name": "z", "units": "1"}))
    t = ds["t"].values
    tip = ds["tip_100"].values
    velocity = np.gradient(tip, t) if len(t) > 1 and np.isfinite(tip).all() else \
        np.full(len(t), np.nan)
    ds["tip_velocity"] = ("time", velocity, {"long_name": "d tip_100 / dt", "units": "1"})
    for probe in chosen[:len(RAYS)]:
        ds[probe.name].attrs["direction"] = probe.direction.tolist()
    ds.attrs["seed_centre"] = seed_centre(config).tolist()
    if stepper.kind == "gauss_band":
        ds = gauss_band_extras(ds, stepper, config)
    return ds


def gauss_fine_psi(f, config, units: str = "1") -> dict:
    """The Gauss band's last psi (Karma-Rappel's phi) on a grid of :data:`FINE_STRIDE` mean
    spacings of the cloud (nodes on the box's lower walls), cropped to the crystal and three
    nodes around it, as the 3D band's ``phi_fine`` (:func:`sphpf.scenes.kr_steady_tip3d.
    fine_phi`); ``units``: the coordinates'."""
    lower, upper = bounds(config)
    spacing = FINE_STRIDE * f.cloud.spacing
    n = f.cloud.n
    solid = f.cloud.x[:n][phase_of(f.cloud_psi[:n], f.params.name) >= 0.5]
    top = solid.max(axis=0) if len(solid) else lower
    field = cloud_on_grid(f.cloud, f.cloud_psi, lower,
                          np.minimum(upper, top + 3.0 * spacing), spacing)
    coords = {f"fine_{a}": (f"fine_{a}", lower[k] + spacing * np.arange(field.shape[k]),
                            {"units": units}) for k, a in enumerate("xyz")}
    return {"phi_fine": xr.DataArray(field, dims=("fine_x", "fine_y", "fine_z"),
                                     coords=coords,
                                     attrs={"long_name": "the phase field at the end from the "
                                            "Gauss band (MLS-S4 on a grid, cropped to the "
                                            "crystal)", "units": "1"})}


def gauss_band_extras(ds: xr.Dataset, stepper, config, units: str = "1") -> xr.Dataset:
    """A 3D Gauss band result's final phase field on a grid (:func:`gauss_fine_psi`: the
    figure's and the VTI's, the cloud being no grid) and the mesh's tetrahedra (the VTU's
    cells)."""
    ds = ds.assign(gauss_fine_psi(stepper.fields(), config, units))
    ds["tetrahedra"] = (("cell", "corner"), stepper.disc.particles.mesh.tetrahedra,
                        {"long_name": "tetrahedra of the domain nodes (the export's cells)",
                         "units": "1"})
    return ds

