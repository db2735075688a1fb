"""Scene ``pfhub_bm3``: PFHub benchmark 3, dendritic growth of a pure undercooled melt in the
Karma-Rappel model (:mod:`sphpf.models.karma_rappel`; usnistgov/pfhub,
``benchmarks/benchmark3.ipynb``), by the particle solver (``solver=sph_pfm``) or the FD
baseline (``solver=fd``, e.g. ``+method=fd9``).

The benchmark: one quarter of a solid seed of radius ``scene.radius`` (8) centred on the
lower-left corner (0, 0) of the square ``[0, L]^2`` (``geometry.length``, 960), phi = 0 on
the circle with the equilibrium profile ``phi = tanh((R - r) / (sqrt 2 W0))`` (a diffuse
interface of width W0), ``U = Delta`` (``model.undercooling``, -0.3) everywhere, no flux on
every side (ghost particles, mirrored cells), to ``t = 1500`` (``t_end``; a reduced case is
``geometry.length=48 t_end=100``). The whole square is discretized (particles or cells); with
``narrow_band=on`` phi lives on a band of lattice nodes of spacing ``narrow_band.spacing`` (in
W0) and U on coarser particles everywhere (``particles.spacing``), so that the 960 W0 square
costs what its interface costs, not its area (:mod:`sphpf.steppers.band`: the Karma-Rappel
update, each field at its own explicit bound, the latent heat ``1/2 dphi`` brought back
conservatively; with ``narrow_band.fine_heat`` U on the band's nodes too).

Recorded every ``output.every`` steps (PFHub's quantities): ``solid_area``
``int (phi + 1) / 2 dV`` (PFHub calls it the "solid fraction") and ``solid_fraction``, its
ratio to the domain's area; ``free_energy`` (KR5), ``int [W(n)^2 |grad phi|^2 / 2 + f_chem]
dV`` with the solver's own gradient (particles: Eq. 19 with ghosts; FD: central differences
with mirrored cells); the tip position along ``y = 0``, the last crossing of ``phi = 0``
(``tip_phi0``) and of ``phi = 0.5`` (``tip_phi05``, PFHub's tip); at the end the
``phi = 0`` contour (ordered lines, NaN between lines), the final fields, and the run's
wall time and peak memory. On the band the series are measured on its lattice:
``solid_area`` over the inside nodes (outside the band they hold +-1), the tips along the
lattice row y = 0, ``free_energy`` with the gradient term on the band's coefficient nodes
(Eq. 19) and ``f_chem`` on every inside node (U by Eq. 34 on the active nodes, from the
nearest domain particle elsewhere, where ``f_chem`` is linear in U); and the band's own
records (size, rebuilds, the phi = 0 contour's margin, the latent heat's two sides).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import xarray as xr
from scipy.spatial import cKDTree

from sphpf import ConfigError
from sphpf.config import fail
from sphpf.diagnostics import last_crossing
from sphpf.discretization import band
from sphpf.discretization.components import build_domain, check_derived_spacing, check_domain
from sphpf.driver import outputs
from sphpf.driver import probes as P
from sphpf.driver.run import run_scene
from sphpf.io import Checkpoints
from sphpf.models import karma_rappel
from sphpf.models.karma_rappel import KarmaRappelParams
from sphpf.scenes.samplers3d import cloud_ray
from sphpf.solvers.band import interpolate_rows
from sphpf.steppers import Problem, build
from sphpf.steppers.band_keys import band_kernel, check_band_keys, check_half_width

DEFAULT_T_END = 1500.0  # PFHub: "All solutions should be run to at least t = 1500"
# default particle (and FD grid) spacing, in W0: about 10 points across the 4-5 W0 wide
# interface (-0.9 < phi < 0.9)
SPACING_PER_W0 = 0.4
LEVELS = {"tip_phi0": 0.0, "tip_phi05": 0.5}


@dataclass
class PfhubBm3Scene:
    name: str = "pfhub_bm3"
    radius: float = 8.0  # seed radius R (phi = 0 on it), centred on the corner (0, 0)
    dt_safety: float = 0.9  # dt=auto takes this fraction of the explicit bound


def scene_spacing(config) -> float:
    """``particles.spacing``, or 0.4 W0 when it is null."""
    return config.particles.spacing or SPACING_PER_W0 * config.model.W0


def model_params(config) -> KarmaRappelParams:
    """``model.*`` (theta0 in degrees) as KarmaRappelParams (radians), errors named
    ``model.<key>``."""
    values = {f.name: getattr(config.model, f.name)
              for f in dataclasses.fields(KarmaRappelParams)}
    values["theta0"] = math.radians(values["theta0"])
    try:
        return KarmaRappelParams(**values)
    except ConfigError as err:
        raise ConfigError(str(err).replace("KarmaRappelParams.", "model.")) from err


def validate(config) -> None:
    scene = config.scene
    if config.model.name != "karma_rappel":
        raise ConfigError(f"model = {config.model.name!r} is not allowed for "
                          f"scene={scene.name}: the benchmark is the Karma-Rappel model "
                          "(model=karma_rappel)")
    if config.geometry.name != "square":
        raise ConfigError(f"geometry = {config.geometry.name!r} is not allowed for "
                          f"scene={scene.name}: the benchmark's domain is a square "
                          "(geometry=square)")
    if list(config.geometry.origin) != [0.0, 0.0]:
        raise ConfigError(f"geometry.origin = {list(config.geometry.origin)!r} is not allowed "
                          f"for scene={scene.name}: the seed sits on the corner (0, 0), so "
                          "[0, 0]")
    if config.solver.name not in ("sph_pfm", "fd"):
        raise ConfigError(f"solver = {config.solver.name!r} is not allowed: one of "
                          "['sph_pfm', 'fd']")
    build_domain(config)  # geometry.length itself first: the radius is checked against it
    if config.narrow_band.enabled:  # the band's own keys before the spacings derived below
        check_band_keys(config, " (in W0)")
    if not (isinstance(scene.radius, (int, float)) and 0 < scene.radius
            < 0.5 * config.geometry.length):
        raise ConfigError(f"scene.radius = {scene.radius!r} is not allowed: in (0, "
                          f"geometry.length / 2 = {0.5 * config.geometry.length:g})")
    if not 0 < scene.dt_safety <= 1:
        raise ConfigError(f"scene.dt_safety = {scene.dt_safety!r} is not allowed: in (0, 1]")
    model_params(config)  # the typed model keys before the spacings derived from W0
    source = f"{SPACING_PER_W0:g} model.W0"
    check_derived_spacing(config, check_domain(config, scene_spacing(config), source),
                          scene_spacing(config), source)
    if config.narrow_band.enabled:
        validate_band(config)


def initial_phi(points: np.ndarray, radius: float, W0: float) -> np.ndarray:
    """The quarter seed at the corner: ``tanh((R - r) / (sqrt 2 W0))``, phi = 0 at r = R."""
    return np.tanh((radius - np.hypot(points[:, 0], points[:, 1])) / (math.sqrt(2.0) * W0))


def band_spacing(config) -> float:
    """``narrow_band.spacing`` W0, or half the domain particles' spacing when it is null."""
    nb = config.narrow_band.spacing
    return nb * config.model.W0 if nb is not None else 0.5 * scene_spacing(config)


def validate_band(config) -> None:
    """The ``narrow_band.*`` keys for the benchmark; a band too narrow or too coarse for the
    interface (3.107 W0 wide) is refused naming its key."""
    nb = config.narrow_band  # check_band_keys: validate checked those first
    if nb.psi_dt_safety is not None:  # its schedule is band_schedule's, at both bounds
        fail("narrow_band.psi_dt_safety", nb.psi_dt_safety, "null for scene=pfhub_bm3 (each "
             "field steps at scene.dt_safety of its own bound)")
    width = karma_rappel.WIDTH_PER_W0 * config.model.W0
    spacing = band_spacing(config)
    if spacing > 0.5 * width:
        fail("narrow_band.spacing" if nb.spacing is not None else "narrow_band.spacing (null: "
             "half particles.spacing)", spacing / config.model.W0,
             f"at least 2 band nodes per interface width ({width:.4g} = "
             f"{karma_rappel.WIDTH_PER_W0:.4g} model.W0): <= {0.5 * width / config.model.W0:.4g}")
    if spacing > scene_spacing(config) * (1.0 + 1e-9):
        fail("narrow_band.spacing", spacing / config.model.W0,
             f"no coarser than the domain particles (particles.spacing "
             f"{scene_spacing(config):g}; the band's is {spacing:g} with model.W0 = "
             f"{config.model.W0:g}): the band carries the interface's resolution")
    check_half_width(nb, band_kernel(config).h * spacing, width)


def axis_row(lattice: band.Lattice, length: float) -> np.ndarray:
    """The inside lattice nodes on y = 0 (the bottom wall), by x: the tips' ray."""
    j = int(round(-lattice.origin[1] / lattice.spacing))
    i = np.arange(lattice.nx)
    x = lattice.origin[0] + lattice.spacing * i
    ids = j * lattice.nx + i[(x > -1e-9 * lattice.spacing) & (x < length + 1e-9)]
    return ids[lattice.inside[ids]]


def band_free_energy(stepper, lattice, sets, inside, nearest, params) -> float:
    """(KR5) on the lattice (module docstring): the gradient term on the coefficient nodes,
    ``f_chem`` on every inside node."""
    phi = stepper.psi
    U = stepper.T[nearest]
    if stepper.U_fine is not None:  # U on the band
        U_active = stepper.U_fine[sets.active]
    else:
        U_active = np.empty(len(sets.active))
        interpolate_rows(stepper.T, sets.active, stepper.row_of, stepper.row_index,
                         stepper.row_weight, U_active)
    U_lattice = np.zeros(lattice.size)
    U_lattice[inside] = U
    U_lattice[sets.active] = U_active
    c = sets.coefficient[lattice.inside[sets.coefficient]]
    diff = phi[c[:, None] + stepper.offsets[None, :]] - phi[c, None]
    gx, gy = diff @ stepper.dNdx, diff @ stepper.dNdy  # Eq. 19
    W, _ = karma_rappel.anisotropy_of_angle(np.arctan2(gy, gx), params)
    gradient = float(lattice.volume[c] @ (0.5 * W**2 * (gx**2 + gy**2)))
    chem = karma_rappel.chemical_energy(phi[inside], U_lattice[inside], params.coupling)
    return gradient + float(lattice.volume[inside] @ chem)


# --------------------------------------------------------------------------- the probes


class SolidArea(P.Probe):
    """``int (phi + 1) / 2 dV`` (PFHub's "solid fraction"), over the particles' or cells'
    volumes, or the band lattice's inside nodes; ``solid_fraction`` divides by ``area``."""

    long_name = "integral of (phi + 1) / 2 (PFHub's solid fraction)"

    def __init__(self, area: float | None = None):
        self.area = area
        self.name = "solid_area" if area is None else "solid_fraction"
        if area is not None:
            self.long_name = "solid_area / domain area"

    def _value(self, area: float) -> float:
        return area if self.area is None else area / self.area

    def particles(self, f):
        return self._value(float(np.sum(0.5 * (f.psi + 1.0) * f.volume)))

    grid = particles
    grid3d = particles  # the 3D grid's cell volumes: a solid volume

    def band3d(self, f):  # every inside node of the 3D key grid, by its cell's volume
        return self._value(float(f.lattice.volume @ (0.5 * (f.lattice_psi + 1.0))))

    def band(self, f):
        phi_in = f.lattice_psi[f.inside]
        return self._value(float(f.lattice.volume[f.inside] @ (0.5 * (phi_in + 1.0))))

    def gauss_band(self, f):  # every Gauss point, by its Gauss weight
        n = f.cloud.n
        return self._value(float(f.cloud.volume[:n] @ (0.5 * (f.cloud_psi[:n] + 1.0))))


class FreeEnergy(P.Probe):
    """F (KR5), ``int [W(n)^2 |grad phi|^2 / 2 + f_chem] dV``, with each method's gradient:
    Eq. 19 with ghosts (particles), central differences with mirrored cells (grid), the band
    stencil on the coefficient nodes (band)."""

    name = "free_energy"
    long_name = "F = integral of W(n)^2 |grad phi|^2 / 2 + f_chem (KR5)"

    def __init__(self):
        self._nearest = None  # the band: U of f_chem off the band, its nearest particle

    def _total(self, f, phi_x, phi_y):
        density = karma_rappel.free_energy_density(f.psi, f.T, phi_x, phi_y, f.params)
        return float(np.sum(density * f.volume))

    def particles(self, f):
        return self._total(f, *f.gradient())

    def grid(self, f):
        psi, dx = f.state.psi, f.grid.dx  # mirrored ghost cells: zero normal derivative
        phi_x = (psi[1:-1, 2:] - psi[1:-1, :-2]) / (2 * dx)
        phi_y = (psi[2:, 1:-1] - psi[:-2, 1:-1]) / (2 * dx)
        return self._total(f, phi_x.ravel(), phi_y.ravel())

    def band(self, f):
        if self._nearest is None:
            self._nearest = cKDTree(f.x).query(f.lattice_x[f.inside])[1]
        return band_free_energy(f.stepper, f.lattice, f.sets, f.inside, self._nearest,
                                f.params)


class AxisTip(P.Probe):
    """The tip along y = 0: the last crossing of phi = ``level`` (particles on the axis;
    the band's lattice row; the cells' wall values, ``phi(0) = (9 phi_1 - phi_2) / 8``
    from phi = a + b y^2 with zero slope at the wall, second order)."""

    def __init__(self, name: str, level: float, length: float):
        self.name, self.level, self.length = name, level, length
        self.long_name = (f"tip position along y = 0: last phi = {level:g} crossing" +
                          (" (PFHub's tip)" if level == 0.5 else ""))
        self._axis = None

    def particles(self, f):
        """The particles on the axis (y = 0; in 3D y = z = 0, the octant's x axis)."""
        if self._axis is None:
            on_axis = np.flatnonzero(np.abs(f.x[:, 1:]).max(axis=1) < 1e-6 * f.spacing)
            self._axis = on_axis[np.argsort(f.x[on_axis, 0])]
        return last_crossing(f.x[self._axis, 0], f.psi[self._axis], self.level)

    def band(self, f):
        if self._axis is None:
            self._axis = axis_row(f.lattice, self.length)
        return last_crossing(f.lattice_x[self._axis, 0], f.lattice_psi[self._axis],
                             self.level)

    def grid(self, f):
        wall = (9.0 * f.state.psi[1, 1:-1] - f.state.psi[2, 1:-1]) / 8.0
        return last_crossing(f.grid.x, wall, self.level)

    def band3d(self, f):
        """The 3D band's key grid on the octant's x axis (y = z = 0: its nodes lie on it)."""
        if self._axis is None:
            lattice = f.lattice
            pad = lattice.pad
            self._axis = lattice.flat(pad + np.arange(lattice.cells[0] + 1), pad, pad)
        return last_crossing(f.lattice.points(self._axis)[:, 0], f.lattice_psi[self._axis],
                             self.level)

    def gauss_band(self, f):
        """The Gauss band's cloud along the x axis from the domain's lower corner (MLS-S4
        rows over its points and mirror ghosts, built once: :func:`sphpf.scenes.samplers3d.
        cloud_ray`)."""
        if self._axis is None:
            box = np.array([np.asarray(corner, dtype=float) for corner in f.domain.bbox])
            r, rows = cloud_ray(f.cloud, box[0], np.eye(box.shape[1])[0], box)
            self._axis = (box[0, 0] + r, rows)
        x, rows = self._axis
        return last_crossing(x, rows @ f.cloud_psi, self.level)

    def grid3d(self, f):
        """The octant's x axis (y = z = 0): the wall formula in y and in z."""
        phi = f.field
        w = (9.0 / 8.0, -1.0 / 8.0)
        axis = sum(w[j] * w[k] * phi[k, j, :] for j in (0, 1) for k in (0, 1))
        return last_crossing(f.grid.axis(0), axis, self.level)


def probes(config, band_run: bool) -> list:
    """PFHub's series, and on the band its own records."""
    length = config.geometry.length
    chosen = [SolidArea(), SolidArea(length**2), FreeEnergy(),
              *(AxisTip(key, level, length) for key, level in LEVELS.items()),
              P.PhaseExtreme("phi_min", low=True), P.PhaseExtreme("phi_max", low=False)]
    if band_run:
        chosen += P.band_probes(
            "1/2 sum_b V_b (phi_b - phi_b^0), latent heat released on the band",
            "sum_d V_d (U_d - U_d^0) on the domain particles", "phi = 0 contour")
    return chosen


# --------------------------------------------------------------------------- the run

NAMES = {"psi": "phase field phi (+1 solid, -1 liquid)",
         "T": "reduced temperature U = (T - T_m) / (L / c_p)"}


def problem(config) -> Problem:
    params = model_params(config)

    def initial(domain, points):
        return initial_phi(points, config.scene.radius, params.W0), None, params.undercooling

    return Problem(params, scene_spacing(config), DEFAULT_T_END, initial,
                   band_spacing(config) if config.narrow_band.enabled else None)


def run(config, checkpoints: Checkpoints | None = None, t_end: float = DEFAULT_T_END,
        record_interval: float | None = None, extra_probes=()) -> xr.Dataset:
    """The benchmark's result. A scene built on it (:mod:`sphpf.scenes.kr_steady_tip`)
    gives its own ``t_end`` (``t_end`` null), ``record_interval`` (time between records,
    instead of ``output.every`` steps) and ``extra_probes``."""
    resume = checkpoints.resume[0] if checkpoints is not None and checkpoints.resume else None
    stepper = build(config, problem(config), config.narrow_band.enabled, resume)
    output = None if record_interval is None else dataclasses.replace(
        config.output, every=max(1, round(record_interval / stepper.dt)))
    chosen = [*probes(config, stepper.kind == "band"), *extra_probes]
    ds, outcome = run_scene(config, stepper, chosen, t_end, checkpoints, names=NAMES,
                            headline=("tip_phi05", "solid_fraction"), snapshots=False,
                            output=output)
    contour = P.ZeroContour(config.geometry.length)(stepper.final_fields(outcome.last))
    ds = ds.assign({
        "contour_x": ("contour_point", contour[:, 0],
                      {"long_name": "final phi = 0 contour, x (NaN between lines, longest "
                                    "first)", "units": "1"}),
        "contour_y": ("contour_point", contour[:, 1],
                      {"long_name": "final phi = 0 contour, y", "units": "1"}),
        **(outputs.walls(stepper.domain) if stepper.kind != "grid" else {})})
    ds.attrs["coupling_lambda"] = float(stepper.params.coupling)
    return ds
