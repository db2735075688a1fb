"""Scene ``heat``: the heat equation alone with zero-flux walls on any geometry and particle
distribution, to test the boundaries (paper section 2.2.3) before the phase field exists.

    dT/dt = D lap T in the domain,  grad T . n = 0 on its walls,  T(x, 0) = ``scene.initial``.

The Laplacian is Brookshaw's (Eq. 22) from the chosen family's gradients, over the domain
particles and the ghosts. Ghost values are linear in the domain values, ``T_g = G T_d``
(``sphpf.boundary.maps.GhostMap``), and are folded into the operator once:
``L = L_dd + L_dg G``. ``boundary.ghosts = mirror`` (default): layers of ghosts out to the
support radius, each valued by interpolation at its mirror point; ``parent``: the paper's one
ghost per boundary particle with its parent's value (Eqs. 89-90).

Before any step the operator's spectrum is checked (``sphpf.stability``): modes that grow at
any dt stop the run with a :class:`sphpf.NumericalError` (``scene.allow_growing=true`` lets
a study go on), and forward Euler runs at ``dt: auto`` = ``scene.dt_safety`` x the bound or
at a given dt under it.

Initial fields (``scene.initial``), with their exact decay where there is one:

- ``mode`` (default): the geometry's exact mode below (square, disk, box, octant, sphere);
- ``mode_square``: ``cos(pi x'/L) cos(pi y'/L)`` on the square ``[x0, x0 + L]^2``
  (``x' = x - x0``), decaying as ``exp(-2 pi^2 D t / L^2)``;
- ``mode_disk``: ``J0(k r)`` on the disk of radius R, ``k R = j'_{0,1} = 3.8317`` (the first
  zero of J1 = -J0'), decaying as ``exp(-k^2 D t)``;
- ``mode_box``: ``cos(pi x'/Lx) cos(pi y'/Ly) cos(pi z'/Lz)`` on the box or the octant
  ``[x0, x0 + Lx] x [y0, y0 + Ly] x [z0, z0 + Lz]``, decaying as
  ``exp(-pi^2 D (1/Lx^2 + 1/Ly^2 + 1/Lz^2) t)``;
- ``mode_sphere``: the spherical ``j0(k r) = sin(k r) / (k r)`` in the ball of radius R,
  ``k R = 4.4934`` (the first positive root of ``j0' = -j1``, ``tan(kR) = kR``), decaying as
  ``exp(-k^2 D t)``;
- ``random``: smooth noise from ``scene.seed``, a sum of the low Fourier modes
  ``cos(p pi u + a) cos(q pi v + b)`` (``p, q <= scene.modes``, ``u, v`` the bounding box
  coordinates in [0, 1]) with random amplitudes and phases, scaled to [0, 1] (in 3D with a
  third factor ``cos(r pi w + c)``).

The default ``t_end`` is the time at which the exact mode's amplitude is 1/e (for ``random``:
that of the bounding box's slowest mode, ``E^2 / (pi^2 D)``, E its largest side).
"""

from __future__ import annotations

import dataclasses
import itertools
import logging
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import xarray as xr
from scipy.optimize import brentq
from scipy.special import j0, jn_zeros

from sphpf import ConfigError, NumericalError
from sphpf.discretization.build import discretize
from sphpf.discretization.components import check_domain
from sphpf.geometry import dimension
from sphpf.geometry.domain import Domain
from sphpf.particles import DOMAIN, GHOST
from sphpf.solvers import linear
from sphpf.stability import RANDOM_WAY_OUT, forward_euler_report

log = logging.getLogger(__name__)

INITIAL = ("mode", "mode_square", "mode_disk", "mode_box", "mode_sphere", "random")
# scene.initial=mode per geometry
MODES = {"square": "mode_square", "disk": "mode_disk", "box": "mode_box", "octant": "mode_box",
         "sphere": "mode_sphere"}
J1_ZERO = float(jn_zeros(1, 1)[0])  # k R for J0(k r) with zero flux at r = R: 3.8317
# k R for the spherical j0(k r) with zero flux at r = R: the first positive root of
# tan(x) = x, 4.4934
SPHERICAL_J1_ZERO = float(brentq(lambda x: np.tan(x) - x, 4.4, 4.6))


@dataclass
class HeatScene:
    name: str = "heat"
    diffusivity: float = 1.0  # D in dT/dt = D lap T
    initial: str = "mode"  # mode (the geometry's) | mode_square | mode_disk | random
    seed: int = 0  # random initial field's seed (conf: ${seed})
    modes: int = 3  # random initial field: Fourier modes per axis
    snapshots: int = 11  # recorded fields, equally spaced in [0, t_end]
    dt_safety: float = 0.9  # dt=auto takes this fraction of the explicit stability bound
    allow_growing: bool = False  # run on even if the operator has modes that grow at any dt
    conservative: bool = False  # volume-symmetrized fluxes: V^T L = 0, the mean is conserved


def validate(config) -> None:
    check_domain(config)  # the geometry's own parameters first, named geometry.<key>
    # (2D or 3D: the dimension is the geometry's, and the scene's code is the same in both)
    scene = config.scene
    if not scene.diffusivity > 0:
        raise ConfigError(f"scene.diffusivity = {scene.diffusivity!r} is not allowed: must be > 0")
    if scene.initial not in INITIAL:
        raise ConfigError(f"scene.initial = {scene.initial!r} is not allowed: one of "
                          f"{list(INITIAL)}")
    if scene.initial == "mode" and config.geometry.name not in MODES:
        raise ConfigError(f"scene.initial = 'mode' is not allowed on geometry="
                          f"{config.geometry.name}: exact modes exist for {sorted(MODES)}; "
                          "use scene.initial=random")
    needs = {"mode_square": ("square",), "mode_disk": ("disk",), "mode_box": ("box", "octant"),
             "mode_sphere": ("sphere",)}.get(scene.initial)
    if needs is not None and config.geometry.name not in needs:
        raise ConfigError(f"scene.initial = {scene.initial!r} is not allowed on geometry="
                          f"{config.geometry.name}: it is the exact mode of geometry="
                          f"{' or '.join(needs)}; use scene.initial=random")
    if config.geometry.name == "bar":
        raise ConfigError("geometry = 'bar' is not allowed for scene=heat (a 2D scene): use "
                          "scene=diffusion_1d")
    if config.plot.particles and dimension(config.geometry.name) == 3:
        raise ConfigError("plot.particles = true is not allowed on a 3D geometry: the "
                          "particles' figure is 2D (T_final.png shows 3D mid-plane slices)")
    if not isinstance(scene.modes, int) or scene.modes < 1:
        raise ConfigError(f"scene.modes = {scene.modes!r} is not allowed: an integer >= 1")
    if not isinstance(scene.snapshots, int) or scene.snapshots < 2:
        raise ConfigError(f"scene.snapshots = {scene.snapshots!r} is not allowed: an integer "
                          ">= 2 (the initial and the final field)")
    if not 0 < scene.dt_safety <= 1:
        raise ConfigError(f"scene.dt_safety = {scene.dt_safety!r} is not allowed: in (0, 1]")
    if config.steps is not None and config.t_end is not None:
        raise ConfigError("steps and t_end are both set: give one (steps x dt = t_end)")


# --------------------------------------------------------------------------- building


def conservative(matrix: sp.csr_matrix, volume: np.ndarray) -> sp.csr_matrix:
    """The operator with volume-symmetrized fluxes: ``V_i L'_ij = (V_i L_ij + V_j L_ji) / 2``
    off the diagonal, rows summing to zero.

    Neither Brookshaw's nor the corrected weights from MLS/RBF gradients are symmetric, so
    ``sum_i V_i (L T)_i`` is not zero on irregular particles and the volume-weighted mean
    drifts (by 1-3 % on mesh or random particles). The symmetrized pair fluxes cancel in
    pairs: ``V^T L' = 0`` exactly (the walls' ghosts are already folded in, so no flux
    leaves), and the spectrum is real (``L'`` is self-adjoint in the volume inner product).
    Constants stay in the null space; on a lattice far from walls ``L' = L``.
    """
    off = matrix - sp.diags(matrix.diagonal())
    weighted = sp.diags(volume) @ off
    flux = 0.5 * (weighted + weighted.T)
    off = sp.diags(1.0 / volume) @ flux
    return sp.csr_matrix(off - sp.diags(np.asarray(off.sum(axis=1)).ravel()))


def initial_field(config) -> str:
    """``scene.initial`` with ``mode`` resolved to the geometry's exact mode."""
    initial = config.scene.initial
    return MODES.get(config.geometry.name, initial) if initial == "mode" else initial


def exact_mode(config, domain: Domain, x: np.ndarray):
    """``(phi(x), decay rate)`` of the initial mode, or ``(None, None)`` for ``random``."""
    scene = config.scene
    initial = initial_field(config)
    if initial == "mode_square":
        x0, y0 = domain.bbox[0]
        length = float(domain.bbox[1, 0] - x0)
        phi = np.cos(np.pi * (x[:, 0] - x0) / length) * np.cos(np.pi * (x[:, 1] - y0) / length)
        return phi, 2.0 * np.pi**2 * scene.diffusivity / length**2
    if initial == "mode_box":
        lower, sides = domain.bbox[0], domain.bbox[1] - domain.bbox[0]
        phi = np.prod(np.cos(np.pi * (x - lower) / sides), axis=1)
        return phi, np.pi**2 * scene.diffusivity * float(np.sum(1.0 / sides**2))
    if initial == "mode_sphere":
        centre = 0.5 * (domain.bbox[0] + domain.bbox[1])
        k = SPHERICAL_J1_ZERO / (0.5 * float(domain.bbox[1, 0] - domain.bbox[0, 0]))
        kr = k * np.linalg.norm(x - centre, axis=1)
        return np.sinc(kr / np.pi), k**2 * scene.diffusivity  # sin(kr) / kr
    if initial == "mode_disk":
        centre = 0.5 * (domain.bbox[0] + domain.bbox[1])
        radius = 0.5 * float(domain.bbox[1, 0] - domain.bbox[0, 0])
        k = J1_ZERO / radius
        return j0(k * np.linalg.norm(x - centre, axis=1)), k**2 * scene.diffusivity
    return None, None


def random_field(domain: Domain, x: np.ndarray, modes: int, seed: int) -> np.ndarray:
    """Smooth noise: random low Fourier modes over the bounding box, scaled to [0, 1]."""
    rng = np.random.default_rng(seed)
    u = (x - domain.bbox[0]) / (domain.bbox[1] - domain.bbox[0])
    field = np.zeros(len(x))
    if x.shape[1] == 3:
        for p, q, r in itertools.product(range(modes + 1), repeat=3):
            if p == q == r == 0:
                continue
            amplitude, phase = rng.uniform(-1, 1), rng.uniform(0, 2 * np.pi, 3)
            field += amplitude * np.prod(np.cos(np.array([p, q, r]) * np.pi * u + phase), axis=1)
        return (field - field.min()) / (field.max() - field.min())
    for p in range(modes + 1):
        for q in range(modes + 1):
            if p == q == 0:
                continue
            amplitude, a, b = rng.uniform(-1, 1), rng.uniform(0, 2 * np.pi), \
                rng.uniform(0, 2 * np.pi)
            field += amplitude * np.cos(p * np.pi * u[:, 0] + a) * np.cos(q * np.pi * u[:, 1] + b)
    return (field - field.min()) / (field.max() - field.min())


# --------------------------------------------------------------------------- time loop


def time_step(config, report) -> float:
    """``dt`` from the config, checked against the operator's forward-Euler bound."""
    dt = config.dt
    if dt is None or dt == "auto":
        return config.scene.dt_safety * report.dt_max
    if dt > report.dt_max:
        raise ConfigError(f"dt = {dt:g} is not allowed: above the forward-Euler stability bound "
                          f"dt <= {report.dt_max:.4g} of this operator; use dt=auto or a "
                          "smaller dt")
    return float(dt)


def run(config) -> xr.Dataset:
    scene = config.scene
    disc = discretize(config)
    domain, particles, ghosts, interp = disc.domain, disc.particles, disc.ghosts, disc.interp
    n = len(particles)
    laplacian = disc.ops.folded_laplacian()
    if scene.conservative:
        laplacian = conservative(laplacian, particles.volume)
    operator = scene.diffusivity * laplacian
    if scene.conservative:
        report = forward_euler_report(operator)
    else:  # D times the unit Laplacian's report (kept with the discretization in its cache)
        unit, d = disc.spectrum(), scene.diffusivity
        report = dataclasses.replace(unit, dt_max=unit.dt_max / d, max_real=unit.max_real * d,
                                     spectral_radius=unit.spectral_radius * d,
                                     gershgorin_dt=unit.gershgorin_dt / d,
                                     resolution=unit.resolution * d)
    log.info("%d particles, %d ghosts (%s); %s", n, len(ghosts.x), config.boundary.ghosts,
             report.describe())
    if report.growing and not scene.allow_growing:
        raise NumericalError(
            f"the heat operator ({config.kernel.family} on {config.particles.distribution} "
            f"particles, {config.boundary.ghosts} ghosts) has modes that grow at any dt: largest "
            f"real part of its spectrum {report.max_real:.4g} > 0 (spectral radius "
            f"{report.spectral_radius:.4g}); set scene.allow_growing=true to run anyway "
            f"({RANDOM_WAY_OUT})"
        )
    dt = time_step(config, report)
    phi, rate = exact_mode(config, domain, particles.x)
    if config.steps is not None:
        t_end = config.steps * dt
    elif config.t_end is not None:
        t_end = float(config.t_end)
    elif rate is not None:
        t_end = 1.0 / rate
    else:
        extent = float(np.max(domain.bbox[1] - domain.bbox[0]))
        t_end = extent**2 / (np.pi**2 * scene.diffusivity)
    times = np.linspace(0.0, t_end, scene.snapshots)
    T0 = phi.copy() if phi is not None else random_field(domain, particles.x, scene.modes,
                                                          scene.seed)
    T, steps = linear.forward_euler(operator, T0, dt, times, config.output.every)
    log.info("%d steps of dt = %.4g to t = %.4g", steps, dt, t_end)
    ds = dataset(config, particles, ghosts, T, times, dt, steps, report, interp, phi, rate,
                 laplacian)
    ds.attrs.update(disc.refit_attrs(config.kernel.gamma))
    return ds


# --------------------------------------------------------------------------- recording


def _add_third_axis(data: dict, coords: dict, x, normal, mesh) -> None:
    """A 3D run's z coordinate and normals, and the tetrahedra of mesh particles (for the
    export)."""
    one = {"units": "1"}
    data["normal_z"] = ("node", normal[:, 2], {"long_name": "ghost's outward normal, z", **one})
    coords["z"] = ("node", x[:, 2], {"long_name": "z", **one})
    if mesh is not None:
        data["tetrahedra"] = (("cell", "corner"), mesh.tetrahedra,
                              {"long_name": "tetrahedra of the domain nodes", **one})


def dataset(config, particles, ghosts, T, times, dt, steps, report, interp, phi, rate,
            laplacian) -> xr.Dataset:
    n, g = len(particles), len(ghosts.x)
    volume = particles.volume
    T_all = np.hstack([T, (ghosts.matrix @ T.T).T])
    x = np.vstack([particles.x, ghosts.x])
    dim = x.shape[1]
    normal = np.vstack([np.zeros((n, dim)), ghosts.normal])
    mean = T @ volume / volume.sum()
    node, snap = ("node",), ("snapshot",)
    one = {"units": "1"}
    data = {
        "T": (("snapshot", "node"), T_all, {"long_name": "temperature", **one}),
        "mean": (snap, mean, {"long_name": "volume-weighted mean of T over the domain", **one}),
        "max": (snap, T.max(axis=1), {"long_name": "max of T over the domain particles", **one}),
        "min": (snap, T.min(axis=1), {"long_name": "min of T over the domain particles", **one}),
        "dt": ((), float(dt), {"long_name": "time step", **one}),
        "dt_bound": ((), report.dt_max,
                     {"long_name": "forward-Euler bound of the folded operator", **one}),
        "max_real_eigenvalue": ((), report.max_real,
                                {"long_name": "largest real part of the operator's spectrum",
                                 **one}),
        "spectral_radius": ((), report.spectral_radius,
                            {"long_name": "spectral radius of the operator", **one}),
        "max_condition": ((), float(interp.condition.max()),
                          {"long_name": "largest local condition number", **one}),
        "n_particles": ((), n, {"long_name": "domain particles", **one}),
        "n_ghosts": ((), g, {"long_name": "ghost particles", **one}),
        "spacing": ((), particles.spacing, {"long_name": "particle spacing", **one}),
        "volume": (node, np.concatenate([volume, np.zeros(g)]),
                   {"long_name": "area weight of the particle (0 for ghosts)", **one}),
        "parent": (node, np.concatenate([np.full(n, -1), ghosts.parent]),
                   {"long_name": "boundary particle a ghost belongs to (-1: domain)", **one}),
        "layer": (node, np.concatenate([np.zeros(n, dtype=np.int64), ghosts.layer]),
                  {"long_name": "ghost layer (0: domain or corner fill)", **one}),
        "is_boundary": (node, np.concatenate([particles.is_boundary, np.zeros(g, bool)]).astype(
            np.int8), {"long_name": "particle on the domain boundary", **one}),
        "normal_x": (node, normal[:, 0], {"long_name": "ghost's outward normal, x", **one}),
        "normal_y": (node, normal[:, 1], {"long_name": "ghost's outward normal, y", **one}),
    }
    coords = {"x": (node, x[:, 0], {"long_name": "x", **one}),
              "y": (node, x[:, 1], {"long_name": "y", **one})}
    if dim == 3:
        _add_third_axis(data, coords, x, normal, particles.mesh)
    if phi is not None:
        data.update(mode_variables(config, T, volume, times, phi, rate, laplacian))
    ds = xr.Dataset(
        data,
        coords={
            "t_snapshot": (snap, times, {"long_name": "time", **one}),
            **coords,
            "kind": (node, np.concatenate([np.full(n, DOMAIN), np.full(g, GHOST)]).astype(
                np.int8), {"long_name": "particle kind", "flag_values": np.array(
                    [DOMAIN, GHOST], dtype=np.int8), "flag_meanings": "domain ghost"}),
        },
    )
    ds.attrs.update({"geometry": config.geometry.name, "distribution":
                     config.particles.distribution, "ghosts": config.boundary.ghosts,
                     "initial": initial_field(config), "steps": steps})
    return ds


def mode_variables(config, T, volume, times, phi, rate, laplacian) -> dict:
    """The exact mode's amplitude against its exact decay, the measured decay rate and the
    mode's Rayleigh quotient (volume weights)."""
    one = {"units": "1"}
    weight = volume * phi
    amplitude = T @ weight / (phi @ weight)
    exact = amplitude[0] * np.exp(-rate * times)
    rayleigh = -float(phi @ (volume * (laplacian @ phi))) / float(phi @ weight)
    return {
        "amplitude": ("snapshot", amplitude,
                      {"long_name": "projection of T on the mode (volume weights)", **one}),
        "amplitude_exact": ("snapshot", exact, {"long_name": "exact amplitude", **one}),
        "amplitude_error": ((), float(amplitude[-1] / exact[-1] - 1.0),
                            {"long_name": "relative amplitude error at t_end", **one}),
        "decay_rate_exact": ((), rate, {"long_name": "exact decay rate of the mode", **one}),
        "decay_rate": ((), decay_rate(amplitude[-1] / amplitude[0], times[-1]),
                       {"long_name": "decay rate measured from the amplitude", **one}),
        "decay_rate_rayleigh": ((), config.scene.diffusivity * rayleigh,
                                {"long_name": "Rayleigh quotient of the mode, -D (phi, L "
                                 "phi) / (phi, phi), volume weights", **one}),
    }


def decay_rate(ratio: float, t: float) -> float:
    """``-log(ratio) / t``; NaN when the amplitude changed sign (a blown-up run)."""
    return float(-np.log(ratio) / t) if ratio > 0 and t > 0 else float("nan")
