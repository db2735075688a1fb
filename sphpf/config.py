"""Configuration schemas and validation.

Plain dataclasses: Hydra registers them in its ConfigStore at the entry point (``sphpf.run``),
and the library takes them without Hydra. The generic range checks live in
:func:`validate_generic`, whose messages name the key, the value and what is allowed; each
scene checks its own keys (``sphpf.scenes``), :func:`sphpf.runner.validate` runs both. This
module knows the variants' registries (their names), no scene, solver or builder.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from typing import Any

from sphpf import ConfigError
from sphpf.approx import FAMILIES, phs
from sphpf.boundary import GHOST_MODES
from sphpf.budget import BYTES_PER_PARTICLE, basis_terms, lattice_neighbours, memory_limit
from sphpf.geometry import dimension
from sphpf.geometry.shapes import DEFAULT_CAVITY, DEFAULT_OUTLINE
from sphpf.geometry.solids import SOLID_SCHEMAS
from sphpf.identity import flatten
from sphpf.integrators import EMBEDDED, SHU_OSHER
from sphpf.models import MODELS
from sphpf.operators import LAPLACIANS
from sphpf.particles import DISTRIBUTIONS


@dataclass
class KernelConfig:
    """Interpolant family and its parameters (``kernel=<name>`` picks a conf/kernel file)."""

    family: str = "rbf_ge"  # registry name in sphpf.approx.FAMILIES
    h: float = 2.5  # support radius, in particle spacings
    gamma: float = 0.01  # RBF shape parameter (Eqs. 40-41); conf files set ${gamma}
    degree: int = 1  # polynomial degree: RBF augmentation 0-2 (rbf_phs 2-4), MLS basis 1-2, SPH 0
    power: int = 3  # rbf_phs only: the polyharmonic spline r^power, odd: 3, 5 or 7
    max_condition: float = 1e30  # refuse local systems worse conditioned than this
    max_reproduction_error: float = 1e-6  # refuse weights that lose polynomial consistency
    # Laplacian weights: corrected (Eq. 22's weights made exact for quadratics on the actual
    # stencil; equal to Eq. 22 on symmetric ones) | brookshaw (Eq. 22 as printed)
    laplacian: str = "corrected"
    # RBF only: a row of the (ghost-folded) Laplacian whose spread sum_j |L_ij| / |L_ii|
    # (j != i; 1 for a positive stencil) exceeds max_spread is refitted with gamma moved
    # 10x away from the flat limit, at most refit_steps times; null: never
    max_spread: float | None = 2.0
    refit_steps: int = 2


@dataclass
class ParticlesConfig:
    """Particle distribution (``particles=<name>``, a key of ``sphpf.particles.DISTRIBUTIONS``)."""

    distribution: str = "lattice"  # lattice | mesh | random
    n: int = 81  # particles per side, for scenes on a structured square (peaks)
    spacing: float | None = None  # particle spacing (mesh: target element size); null: scene's
    # lattice: random displacement, fraction of the spacing; random: null = uniform random
    # points, a number = a lattice jittered by that fraction
    jitter: float | None = 0.0
    seed: int = 0  # random seed for jittered/random particles
    relax: int = 0  # random: iterations of pair repulsion (sphpf.relaxation); 0: as drawn
    structured: bool = False  # mesh: transfinite (structured) triangulation, square only


@dataclass
class BoundaryConfig:
    """Zero-flux walls by ghost particles (paper section 2.2.3), for scenes on a geometry."""

    ghosts: str = "mirror"  # one of sphpf.boundary.GHOST_MODES (mirror | image | parent)
    signed: bool = True  # normals from the signed distance (Eqs. 86-88); false: unsigned (Fig. 5)
    delta2: float | None = None  # parent ghosts' distance delta_2 in spacings; null: Eq. 89's
    # mean neighbour distance
    mirror_h: float = 2.5  # support radius of the mirror-point interpolation (mls_s4), spacings
    corners: bool = True  # mirror: fill the quadrant outside each convex corner (point images)


@dataclass
class PlotConfig:
    """Extra figures (``+plot=particles``)."""

    particles: bool = False  # particles.png: domain particles, ghosts and normals (Figs. 5-6)
    band: bool = False  # band.png: the narrow band's nodes coloured by psi (Fig. 24)


@dataclass
class NarrowBandConfig:
    """The narrow band of the dendrite scenes (paper section 3): psi on a band of refinement
    particles around the interface, T on the domain particles (``narrow_band=on|off``)."""

    enabled: bool = False
    # active band: nodes within this many interface widths (the 10-90 % width of the
    # equilibrium profile, 6.21 eps_bar) of psi in (tol, 1 - tol), each side
    half_width: float = 1.5
    spacing: float | None = None  # band node spacing; null: particles.spacing / 2
    # band particles: lattice (a local lattice of `spacing`) or gauss (the Gauss points of
    # the triangles, in 3D tetrahedra, of particles=mesh, paper section 3)
    refinement: str = "lattice"
    # refinement=gauss: the degree of the triangles' Gauss rule, hence points per triangle:
    # 1 (1), 2 (3), 4 (6), 5 (7), 6 (12); in 3D the tetrahedra's 1 (1), 2 (4), 5 (14),
    # 6 (24); a non-null `spacing` picks it instead
    gauss_degree: int = 2
    # refinement=gauss: the latent heat's way to the domain particles: transfer (the band's
    # K V_b dpsi_b through the transposed Eq. 34 rows, conservative) or shared (the paper's
    # shared domain particles: each its K dpsi_d, psi_d read off the band)
    coupling: str = "transfer"
    tol: float = 1e-3  # psi in (tol, 1 - tol) is the diffuse interface
    # rebuild when psi in (tol, 1 - tol) comes within this many interface widths of the
    # active set's edge
    rebuild_margin: float = 0.5
    # U on the band too (one conductivity): the heat equation stepped on the active nodes at
    # the band's resolution, its ring fed from the domain particles (one-way coupling; in 3D
    # see fine_heat_ring and fine_heat_feedback)
    fine_heat: bool = False
    fine_heat_rkl2: bool = False  # U on the band by RKL2 where it takes fewer stages than substeps
    # 3D band with fine_heat: the domain particles a particle spacing inside the active set
    # take the band's U after each heat step (two-way coupling): none, inject (the node's U)
    # or average (the trilinear hat's volume-weighted mean)
    fine_heat_feedback: str = "none"
    # 3D band with fine_heat: U to the ring from the particles by trilinear or tricubic rows
    fine_heat_ring: str = "trilinear"
    # the band's psi (and U) stencil: the kernel family's weights (plain) or corrected to an
    # isotropic leading error (isotropic: band_stencil.isotropic)
    stencil: str = "plain"
    # psi's step as a fraction of its band bound (null: scene.dt_safety); below the heat
    # step, psi substeps within it (forward Euler's time error, not stability, is the gain)
    psi_dt_safety: float | None = None
    kernel: str | None = None  # the band stencil's family (null: the run's), own h and degree


# Geometry schemas (``geometry=<name>``): ``name`` plus the builder's keyword arguments of
# ``sphpf.geometry.GEOMETRIES[name]``, and the mesh size for ``particles=mesh``.


@dataclass
class SquareGeometry:
    name: str = "square"
    length: float = 6.0  # side L
    origin: list[float] = field(default_factory=lambda: [0.0, 0.0])  # lower-left corner
    mesh_size: float | None = None  # particles=mesh element size; null: particles.spacing


@dataclass
class DiskGeometry:
    name: str = "disk"
    radius: float = 3.0  # R
    centre: list[float] = field(default_factory=lambda: [3.0, 3.0])
    mesh_size: float | None = None


@dataclass
class SquareWithHoleGeometry:
    name: str = "square_with_hole"
    length: float = 6.0
    origin: list[float] = field(default_factory=lambda: [0.0, 0.0])
    hole_radius: float = 0.5
    hole_centre: list[float] | None = None  # null: the square's centre
    mesh_size: float | None = None


@dataclass
class SplineWithCavityGeometry:
    name: str = "spline_with_cavity"
    outline: list[Any] = field(default_factory=lambda: [list(p) for p in DEFAULT_OUTLINE])
    cavity: list[Any] | None = field(default_factory=lambda: [list(p) for p in DEFAULT_CAVITY])
    mesh_size: float | None = None


@dataclass
class BarGeometry:
    name: str = "bar"
    length: float = 50.0
    mesh_size: float | None = None


GEOMETRY_SCHEMAS: dict[str, type] = {
    "square": SquareGeometry, "disk": DiskGeometry, "square_with_hole": SquareWithHoleGeometry,
    "spline_with_cavity": SplineWithCavityGeometry, "bar": BarGeometry, **SOLID_SCHEMAS,
}


@dataclass
class OutputConfig:
    """What a run writes beside ``result.nc``."""

    every: int = 100  # steps between recorded diagnostics in time loops
    snapshots: int = 5  # psi/T fields kept, evenly spread over the records (the last included)
    plot: bool = True  # save a PNG figure beside result.nc where the scene has one
    # steps between checkpoints of a time loop's state (the last two kept; also written on
    # SIGINT/SIGTERM/SIGHUP); null: none. 500 costs under 1 % of the default job's loop.
    checkpoint_every: int | None = 500


def model_schema(name: str, params: type) -> type:
    """The ``model=<name>`` schema: the fields of the model's parameter dataclass with their
    defaults (one place for the paper's values; angles in degrees here), plus the name and the
    model's default time step (a number or "auto"; the top-level dt wins)."""
    return dataclasses.make_dataclass(
        f"{name.title().replace('_', '')}Model",
        [("name", str, field(default=name)),
         *[(f.name, type(f.default), field(default=f.default))
           for f in dataclasses.fields(params)],
         ("dt", Any, field(default="auto"))],
    )


# One schema per registered model (sphpf.models.MODELS); symbols in conf/model/<name>.yaml.
MODEL_SCHEMAS: dict[str, type] = {name: model_schema(name, params)
                                  for name, params in MODELS.items()}


@dataclass
class SolverConfig:
    """``solver=sph_pfm`` (particles) or ``solver=fd`` (the finite-difference baseline)."""

    name: str = "sph_pfm"
    laplacian: int = 9  # fd: 9 (isotropic 9-point) or 5 (5-point); 3D: 19 / 7 (or 9 / 5)
    heat_substeps: Any = 1  # sph_pfm: heat substeps per psi step (auto: psi at its bound)
    weights: str = "float64"  # sph_pfm: the pair weights' dtype (float32: fewer bytes a step)
    bulk_tolerance: float = 1e-9  # sph_pfm: psi this close to 0 or 1 is set to it (flat bulk skips)
    integrator: str = "euler"  # euler, ssprk2 or ssprk3 (sphpf.integrators), every method
    tolerance: float = 1e-4  # dt=adaptive: the largest error estimate of a step on psi, T or U
    # sph_pfm's 3D phase field on lattice particles: the kernel's weights (plain) or
    # moment-corrected (isotropic, fourth, isotropic_lap4: sphpf.discretization.moments3d);
    # auto: isotropic_lap4 there, plain everywhere else (2D, heat)
    stencil: str = "auto"


@dataclass
class CacheConfig:
    """The discretization cache (``sphpf.discretization.cache``)."""

    enabled: bool = True  # false: build every discretization afresh, store nothing
    dir: str = "outputs/.cache"  # where entries live (relative to the working directory)


@dataclass
class Config:
    """A whole run. ``scene`` is the schema of the chosen scene (see ``sphpf.scenes``)."""

    scene: Any = None
    geometry: Any = None  # one of GEOMETRY_SCHEMAS; null: SquareGeometry() (set by validate)
    kernel: KernelConfig = field(default_factory=KernelConfig)
    particles: ParticlesConfig = field(default_factory=ParticlesConfig)
    boundary: BoundaryConfig = field(default_factory=BoundaryConfig)
    output: OutputConfig = field(default_factory=OutputConfig)
    plot: PlotConfig = field(default_factory=PlotConfig)
    # one of MODEL_SCHEMAS; null: kobayashi's (set in __post_init__). Hydra sees a null Any
    # node here, so a config group can merge any model's schema into it (a default instance
    # would type the node as that model's schema and refuse the others).
    model: Any = None
    solver: SolverConfig = field(default_factory=SolverConfig)
    narrow_band: NarrowBandConfig = field(default_factory=NarrowBandConfig)
    cache: CacheConfig = field(default_factory=CacheConfig)
    gamma: float = 0.01  # RBF shape parameter, the top-level key of `kernel=rbf_ge gamma=0.01`
    seed: int = 0  # master random seed
    dt: Any = None  # time step: a number, "auto" (the stability bound's), "adaptive" or null
    steps: int | None = None  # number of time steps (null: from t_end)
    t_end: float | None = None  # end time (null: the scene's default)
    resume: bool = False  # continue from the last checkpoint of this same config

    def __post_init__(self) -> None:
        if self.model is None:
            self.model = MODEL_SCHEMAS["kobayashi"]()


def fail(key: str, value: Any, allowed: str) -> None:
    raise ConfigError(f"{key} = {value!r} is not allowed: {allowed}")


def _positive(key: str, value: Any) -> None:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0 \
            or not math.isfinite(value):
        fail(key, value, "must be a finite number > 0")


def check_finite(config: Config) -> None:
    """No nan or inf anywhere in the config (a nan passes every ``>`` check silently)."""
    # top-level keys first: `gamma=inf` is named as given, not as its copy kernel.gamma
    for key, value in sorted(flatten(config).items(), key=lambda kv: kv[0].count(".")):
        if isinstance(value, float) and not math.isfinite(value):
            fail(key, value, "must be a finite number (no nan or inf)")


def check_particle_count(count: float, key: str, value: Any,
                         per_particle: float = BYTES_PER_PARTICLE) -> None:
    """Refuse a run that would make more particles (``per_particle`` bytes each) than fit."""
    need, limit = count * per_particle, memory_limit()
    if need > limit:
        fail(key, value, f"it makes about {count:.3g} particles, about {need / 2**30:.3g} GiB "
             f"at {per_particle / 1000:.3g} kB each, over the {limit / 2**30:.3g} GiB of "
             "memory available")


def check_support(config: Config, dim: int) -> None:
    """Refuse a support radius that holds fewer neighbours than the basis has terms (the
    local systems would be singular), before any is built."""
    kernel = config.kernel
    have = lattice_neighbours(kernel.h, dim)
    need = FAMILIES[kernel.family].points_per_term * basis_terms(kernel.family, kernel.degree,
                                                                   dim)
    if have < need:
        fail("kernel.h", kernel.h, f"{kernel.family} (degree {kernel.degree}) needs {need} "
             f"points per stencil in {dim}D; a radius of {kernel.h:g} spacings holds {have}")


def check_adaptive(config: Config) -> None:
    """``dt=adaptive``: an integrator with an embedded pair, a tolerance, an end time."""
    if config.solver.integrator not in EMBEDDED:
        fail("solver.integrator", config.solver.integrator, "dt=adaptive needs an embedded "
             "pair: ssprk2 or ssprk3")
    _positive("solver.tolerance", config.solver.tolerance)
    if config.steps is not None:
        fail("steps", config.steps, "dt=adaptive steps to t_end: give t_end, not steps")


def validate_generic(config: Config, needs: tuple[str, ...]) -> Config:
    """Check every generic range (``needs``: what the run's scene builds); raise
    :class:`ConfigError` naming the first bad key."""
    check_finite(config)
    if not isinstance(config.resume, bool):
        fail("resume", config.resume, "true or false")
    substeps = config.solver.heat_substeps
    if substeps != "auto" and (isinstance(substeps, bool) or not isinstance(substeps, int)
                               or substeps < 1):
        fail("solver.heat_substeps", substeps, "auto or an integer >= 1")
    for key, allowed in (("weights", ("float64", "float32")), ("integrator", SHU_OSHER)):
        if getattr(config.solver, key) not in allowed:
            fail(f"solver.{key}", getattr(config.solver, key), " or ".join(allowed))
    if config.solver.stencil not in ("auto", "plain") \
            and dimension(getattr(config.geometry, "name", None)) != 3:
        fail("solver.stencil", config.solver.stencil, "plain in 2D (the moment-corrected "
             "stencils are the 3D lattice particles'; the 2D band's: narrow_band.stencil)")
    tolerance = config.solver.bulk_tolerance
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)) \
            or not 0.0 <= tolerance < 0.1:
        fail("solver.bulk_tolerance", tolerance, "a number in [0, 0.1): 0 keeps every value")
    every = config.output.checkpoint_every
    if every is not None and (not isinstance(every, int) or isinstance(every, bool)
                              or every < 1):
        fail("output.checkpoint_every", every, "null (none) or an integer >= 1 of steps")
    scene, kernel = config.scene, config.kernel
    if kernel.family not in FAMILIES:
        fail("kernel.family", kernel.family, f"one of {sorted(FAMILIES)}")
    _positive("kernel.h", kernel.h)
    if kernel.h < 1.0:
        fail("kernel.h", kernel.h, "the support radius must cover at least 1 particle spacing")
    family = FAMILIES[kernel.family]
    if family.uses_gamma:
        _positive("gamma", kernel.gamma)
    if kernel.degree not in family.degrees:
        fail("kernel.degree", kernel.degree, f"{kernel.family} takes one of {family.degrees}")
    # every family's config carries it (a band kernel rbf_phs takes the run's): checked always
    if isinstance(kernel.power, bool) or kernel.power not in phs.POWERS:
        fail("kernel.power", kernel.power, "the polyharmonic spline r^power of rbf_phs takes "
             f"an odd power: one of {phs.POWERS}")
    if kernel.family == "rbf_phs" and kernel.degree < phs.least_degree(kernel.power):
        fail("kernel.degree", kernel.degree, f"r^{kernel.power} (kernel.power) needs a "
             f"polynomial degree >= {phs.least_degree(kernel.power)}: its local system is "
             "singular on some stencils below it")
    _positive("kernel.max_condition", kernel.max_condition)
    if kernel.laplacian not in LAPLACIANS:
        fail("kernel.laplacian", kernel.laplacian, f"one of {list(LAPLACIANS)}")
    _positive("kernel.max_reproduction_error", kernel.max_reproduction_error)
    if kernel.max_spread is not None and not kernel.max_spread >= 1.0:
        fail("kernel.max_spread", kernel.max_spread, "null or a number >= 1 (a positive "
              "stencil has spread 1)")
    if not isinstance(kernel.refit_steps, int) or kernel.refit_steps < 0:
        fail("kernel.refit_steps", kernel.refit_steps, "an integer >= 0")
    particles = config.particles
    on_geometry = "geometry" in needs
    distributions = sorted(DISTRIBUTIONS) if on_geometry else ["lattice"]
    if particles.distribution not in distributions:
        fail("particles.distribution", particles.distribution,
              f"scene {scene.name} takes one of {distributions}"
              + ("" if on_geometry else " (its own structured particles): add particles=lattice"))
    if not isinstance(particles.n, int) or particles.n < 5:
        fail("particles.n", particles.n, "an integer >= 5 particles per side")
    if not on_geometry:  # the scene's own structured particles: n per side, n^2 (n^3 in 3D)
        dim = max(2, dimension(getattr(config.geometry, "name", None)))
        check_particle_count(float(particles.n) ** dim, "particles.n", particles.n)
    if particles.spacing is not None:
        _positive("particles.spacing", particles.spacing)
    jitter = particles.jitter
    if jitter is None:
        if particles.distribution != "random":
            fail("particles.jitter", jitter, "null (uniform random points) needs "
                  "particles=random; a fraction of the spacing in [0, 0.5) otherwise")
    elif not (isinstance(jitter, (int, float)) and 0.0 <= jitter < 0.5):
        fail("particles.jitter", jitter, "a fraction of the spacing in [0, 0.5)")
    elif particles.distribution == "mesh" and jitter != 0:
        fail("particles.jitter", jitter, "mesh vertices are not jittered: use particles=random")
    if not isinstance(particles.relax, int) or isinstance(particles.relax, bool) \
            or particles.relax < 0:
        fail("particles.relax", particles.relax, "an integer >= 0 (iterations)")
    if particles.relax and particles.distribution != "random":
        fail("particles.relax", particles.relax, "relaxation is for particles=random")
    if particles.structured and particles.distribution != "mesh":
        fail("particles.structured", particles.structured, "only particles=mesh is structured")
    boundary = config.boundary
    if boundary.ghosts not in GHOST_MODES:
        fail("boundary.ghosts", boundary.ghosts, f"one of {list(GHOST_MODES)}")
    if boundary.delta2 is not None:
        _positive("boundary.delta2", boundary.delta2)
    _positive("boundary.mirror_h", boundary.mirror_h)
    if config.geometry is None:
        config.geometry = SquareGeometry()
    for key, schemas in (("geometry", GEOMETRY_SCHEMAS), ("model", MODEL_SCHEMAS)):
        name = getattr(getattr(config, key), "name", None)
        if name not in schemas:
            fail(key, name, f"one of {sorted(schemas)}")
    if not isinstance(config.output.every, int) or config.output.every < 1:
        fail("output.every", config.output.every, "an integer >= 1")
    if not isinstance(config.output.snapshots, int) or config.output.snapshots < 1:
        fail("output.snapshots", config.output.snapshots, "an integer >= 1")
    if on_geometry:
        check_support(config, dimension(config.geometry.name))
    for key, dt in (("dt", config.dt), ("model.dt", config.model.dt)):
        if dt not in (None, "auto", "adaptive"):
            _positive(key, dt)
    if "adaptive" in (config.dt, config.model.dt):
        check_adaptive(config)
    # the FD grid's stencil: 5 or 9 points in 2D; in 3D 7 or 19, or 5 / 9 for their 3D
    # analogues 7 / 19 (sphpf.solvers.fd3d.STENCIL_3D; other solvers ignore it)
    grid3d = config.solver.name == "fd" and dimension(config.geometry.name) == 3
    if grid3d and config.solver.laplacian not in (5, 7, 9, 19):
        fail("solver.laplacian", config.solver.laplacian, "7 or 19 (solver=fd on a 3D "
             "geometry; 5 and 9 name their 3D analogues 7 and 19)")
    if not grid3d and config.solver.laplacian not in (5, 9):
        fail("solver.laplacian", config.solver.laplacian,
             "5 or 9 (7 or 19: solver=fd on a 3D geometry only)")
    if config.steps is not None and (not isinstance(config.steps, int) or config.steps < 0):
        fail("steps", config.steps, "an integer >= 0")
    if config.t_end is not None:
        _positive("t_end", config.t_end)
    return config


def keyed(error: ConfigError, keys: dict[str, str]) -> ConfigError:
    """``error`` with each builder parameter it names replaced by its config key.

    The builders name their parameters (``hole_radius=0.5: ...``, ``spacing must be ...``);
    a run's message names the key (``geometry.hole_radius``, ``particles.spacing``).
    """
    pattern = r"(?<![\w.])(" + "|".join(map(re.escape, keys)) + r")(?=\s*(?:=|<=|:|must\b))"
    return ConfigError(re.sub(pattern, lambda m: keys[m.group(1)], str(error)))
