"""Scene ``seed`` in 3D: Kobayashi's dendrite (:mod:`sphpf.models.kobayashi`, Eq. 26 cubic
in 3D, Eq. 29 in divergence form) grown from a sphere of ``scene.radius`` on the 3D
finite-difference grid (``solver=fd``, ``solver.laplacian`` 7 or 19,
:mod:`sphpf.steppers.grid3d`), on every lattice particle (``solver=sph_pfm
particles=lattice narrow_band=off``: :mod:`sphpf.solvers.sph_pfm3d` through
:mod:`sphpf.steppers.particles`) or on the 3D band (``narrow_band=fine_heat`` or ``on``:
psi, and with ``fine_heat`` T too, on band nodes of ``narrow_band.spacing`` (null: half
``particles.spacing``), T on the lattice particles of ``particles.spacing`` (null: 2 x 2
eps_bar), :mod:`sphpf.steppers.band3d`; the conductivities equal): at the corner of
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
(:func:`padded_grid_sampler`: on a symmetry plane the even wall value, as
``kr_steady_tip`` in 3D reads its axis; the particles' and the band's nodes, which lie on
the walls, by :func:`node_grid_sampler`) sampled every spacing / 4: ``tip_x``, ``tip_y``,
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
from sphpf.diagnostics import Sampler, last_crossing
from sphpf.discretization.components import build_domain
from sphpf.driver import probes as P
from sphpf.driver.run import run_scene
from sphpf.geometry import dimension
from sphpf.geometry.domain import check_size
from sphpf.scenes import dendrite
from sphpf.scenes.seeding import phase_profile
from sphpf.solvers import fd3d
from sphpf.steppers import Problem, build
from sphpf.steppers.band3d import check_band3d
from sphpf.steppers.band_keys import check_band_keys
from sphpf.steppers.particles import check_3d

GEOMETRIES = ("octant", "box")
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



def padded_grid_sampler(padded: np.ndarray, lower: np.ndarray, dx: float) -> Sampler:
    """Triquadratic (3-point Lagrange per axis) interpolation of a 3D cell field with one
    mirrored ghost layer, ``padded[k, j, i]`` at ``lower + (i - 1/2, j - 1/2, k - 1/2) dx``.

    Each point takes the three nodes nearest along each axis, so on a mirror face (a
    symmetry plane, half a cell from the first cells) it reads the even wall value
    ``(9 f_1 - f_2) / 8`` (second order: exact for ``a + b s^2``), as the octant's tips do.
    Points must lie in the cells' box (the ghosts' centres are its outer limit).
    """
    lower = np.asarray(lower, dtype=float)
    limits = np.array(padded.shape[::-1]) - 3  # the largest first node per axis (x, y, z)

    def sample(points: np.ndarray) -> np.ndarray:
        s = (np.asarray(points, dtype=float) - lower) / dx + 0.5  # padded index coordinate
        first = np.clip(np.floor(s - 0.5).astype(int), 0, limits)
        t = s - first  # in [0.5, 1.5] inside: the nodes sit at 0, 1, 2
        weights = np.stack([0.5 * (t - 1.0) * (t - 2.0), -t * (t - 2.0), 0.5 * t * (t - 1.0)])
        values = np.zeros(len(s))
        for c in range(3):
            for b in range(3):
                for a in range(3):
                    values += (weights[a, :, 0] * weights[b, :, 1] * weights[c, :, 2]
                               * padded[first[:, 2] + c, first[:, 1] + b, first[:, 0] + a])
        return values

    return sample


def node_grid_sampler(grid: np.ndarray, lower: np.ndarray, spacing: float) -> Sampler:
    """:func:`padded_grid_sampler` of a field on lattice nodes ``grid[k, j, i]`` at ``lower +
    (i, j, k) spacing`` (a node on every wall): its ghost layer the even mirror across each
    wall (``f_{-1} = f_1``, as the particles' and the band's mirror ghosts), so that a point
    on a wall reads its node's value and between nodes the triquadratic of the nearest
    three per axis (the cells' sampler, half a spacing shifted)."""
    return padded_grid_sampler(np.pad(grid, 1, mode="reflect"), lower - 0.5 * spacing,
                               spacing)


def lattice_sampler(x: np.ndarray, values: np.ndarray, lower: np.ndarray,
                    spacing: float) -> Sampler:
    """:func:`node_grid_sampler` of the lattice particles' ``values`` at ``x``."""
    keys = np.rint((x - lower) / spacing).astype(np.int64)
    grid = np.full(tuple(keys.max(axis=0)[::-1] + 1), np.nan)
    grid[keys[:, 2], keys[:, 1], keys[:, 0]] = values
    return node_grid_sampler(grid, lower, spacing)


def band_sampler(lattice, psi: np.ndarray) -> tuple[Sampler, np.ndarray]:
    """:func:`node_grid_sampler` of the 3D band's key grid (its inside nodes, the last
    values of those the band has left) and the box ``[lower, upper]``."""
    pad, (cx, cy, cz) = lattice.pad, lattice.cells
    grid = psi.reshape(lattice.shape)[pad:pad + cz + 1, pad:pad + cy + 1, pad:pad + cx + 1]
    lower = lattice.origin + pad * lattice.spacing
    return (node_grid_sampler(grid, lower, lattice.spacing),
            np.array([lower, lower + lattice.cells * lattice.spacing]))


def ray_tip_3d(sampler: Sampler, centre: np.ndarray, direction: np.ndarray,
               bounds: np.ndarray, dr: float, level: float = 0.5) -> float:
    """The last ``level`` crossing (:func:`last_crossing`) along ``centre + r direction``
    (a unit vector) sampled every ``dr`` to the edge of the box ``bounds = [lower, upper]``."""
    centre = np.asarray(centre, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        reach = np.where(direction > 1e-15, (bounds[1] - centre) / direction,
                         np.where(direction < -1e-15, (bounds[0] - centre) / direction,
                                  np.inf))
    length = float(max(reach.min(), 0.0))
    r = np.linspace(0.0, length, max(int(np.ceil(length / dr)), 1) + 1)
    return last_crossing(r, sampler(centre + r[:, None] * direction), level)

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
    if band:  # the 3D band's own refusals before the 2D band's keys (as kr_steady_tip's)
        check_band_keys(config)
        check_band3d(config, params)
        dendrite.validate_band(config)
    particles = config.solver.name == "sph_pfm"
    if particles and config.particles.distribution != "lattice":
        fail("particles", config.particles.distribution, "lattice for scene=seed on 3D "
             "particles (the tips read the particles as a node lattice)")
    if particles:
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
    if particles:
        check_lattice(config)
        if band:
            check_band_lattice(config)
    else:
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
                                            @ f.lattice.volume)),
            P.Series("wall_gap", "smallest distance of a psi >= 0.5 cell centre (or node) to "
                     "a wall" + (" (the octant's far faces)" if octant else ""),
                     grid3d=wall_gap(octant), particles=particle_wall_gap(octant),
                     band3d=band_wall_gap(octant)),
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
    return ds

