"""Scene ``diffusion_1d`` (paper section 4.1, Eqs. 96-98, Fig. 12): the heat equation
alone on a bar, compared with the exact series solution and with finite differences.

    f_t = D f_xx on [0, L],  f(0, t) = 1 (Eq. 97),  f_x(L, t) = 0 (Eq. 98),  f(x, 0) = 0.

Particles sit at spacing dx. Boundaries are ghost particles whose values are affine in a
parent particle's value, folded into the operator (so the time loop never touches them):

- zero flux at x = L, ``scene.boundary = mirror`` (default): ghosts at L + k dx, k = 1..,
  out to the support radius, carry the value at the mirror point L - k dx. ``parent`` is
  Eq. 90 as printed: one ghost at L + dx carrying the boundary particle's value, which is
  first-order and leaves the stencil at L one-sided.
- f = f0 at x = 0: ghosts at -k dx carry ``2 f0 - f(k dx)`` (odd reflection). Without
  them the particles next to the wall have one-sided stencils, on which Brookshaw's
  Laplacian is inconsistent (an O(f'/h) error, 40x the FD error here).

The Laplacian is Brookshaw's (Eq. 22) from the chosen family's gradients, corrected to be
exact for quadratics where the stencil is not symmetric (``kernel.laplacian``). The paper steps with
dt = 1 at dx = 0.5, which only backward Euler survives (D dt / dx^2 = 4): ``implicit`` is
backward Euler, ``explicit`` is forward Euler at a dt below the operator's bound. The
finite-difference reference uses the 3-point Laplacian with a mirrored node at L and the
same time scheme and dt.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import xarray as xr

from sphpf import ConfigError
from sphpf.approx import build_interpolants
from sphpf.exact import bar_diffusion
from sphpf.operators import laplacian_matrix, laplacian_weights
from sphpf.solvers import linear
from sphpf.stability import forward_euler_report

log = logging.getLogger(__name__)

DEFAULT_SPACING = 0.5


@dataclass
class Diffusion1DScene:
    name: str = "diffusion_1d"
    length: float = 50.0  # bar length L (Eqs. 96-98)
    diffusivity: float = 1.0  # D in Eq. 96
    left_value: float = 1.0  # f at x = 0 (Eq. 97)
    scheme: str = "implicit"  # implicit (backward Euler, the paper's) | explicit (forward Euler)
    boundary: str = "mirror"  # zero flux at L: mirror ghosts | parent (Eq. 90 as printed)
    snapshot_times: list = field(default_factory=lambda: [0.0, 10.0, 50.0, 100.0, 200.0, 500.0])
    dt_safety: float = 0.9  # dt=auto takes this fraction of the explicit stability bound


def validate(config) -> None:
    scene = config.scene
    for key in ("length", "diffusivity"):
        if not getattr(scene, key) > 0:
            raise ConfigError(f"scene.{key} = {getattr(scene, key)!r} is not allowed: must be > 0")
    if scene.scheme not in ("implicit", "explicit"):
        raise ConfigError(f"scene.scheme = {scene.scheme!r} is not allowed: one of "
                          "['implicit', 'explicit']")
    if scene.boundary not in ("mirror", "parent"):
        raise ConfigError(f"scene.boundary = {scene.boundary!r} is not allowed: one of "
                          "['mirror', 'parent']")
    if not 0 < scene.dt_safety <= 1:
        raise ConfigError(f"scene.dt_safety = {scene.dt_safety!r} is not allowed: in (0, 1]")
    times = scene.snapshot_times
    if not isinstance(times, (list, tuple)) or not times or any(
            isinstance(t, bool) or not isinstance(t, (int, float)) or not 0 <= t < math.inf
            for t in times):
        raise ConfigError(f"scene.snapshot_times = {times!r} is not allowed: a list of "
                          "finite times >= 0")
    spacing = config.particles.spacing or DEFAULT_SPACING
    if spacing * 4 > scene.length:
        raise ConfigError(f"particles.spacing = {spacing} is not allowed: the bar needs at "
                          "least 4 spacings")


def ghosts(scene, spacing: float, support: float, n: int):
    """Ghost particles as (position, parent index, sign, offset): f = sign f[parent] + offset."""
    layers = int(np.floor(support / spacing * (1.0 + 1e-9)))
    length = scene.length
    if scene.boundary == "mirror":
        right = [(length + k * spacing, n - 1 - k, 1.0, 0.0) for k in range(1, layers + 1)]
    else:  # Eq. 90 as printed: one ghost at the mean neighbour spacing, the parent's value
        right = [(length + spacing, n - 1, 1.0, 0.0)]
    left = [(-k * spacing, k, -1.0, 2.0 * scene.left_value) for k in range(1, layers + 1)]
    return right + left


def operators(config, x: np.ndarray, spacing: float):
    """Meshfree and finite-difference Laplacians ``M f + g`` on the n particles.

    Returns (M_meshfree, g_meshfree, M_fd, interpolants); the Dirichlet row 0 is zero.
    """
    kernel = config.kernel
    n = x.shape[0]
    support = kernel.h * spacing
    ghost_list = ghosts(config.scene, spacing, support, n)
    points = np.vstack([x, np.array([[g[0]] for g in ghost_list])])
    interp = build_interpolants(
        kernel.family, x, points, support, volume=np.full(points.shape[0], spacing),
        gamma=kernel.gamma, degree=kernel.degree, power=kernel.power,
        max_condition=kernel.max_condition, max_reproduction_error=kernel.max_reproduction_error,
    )
    weights = laplacian_weights(x, points, interp, kernel.laplacian)
    full = laplacian_matrix(interp.indptr, interp.indices, weights, points.shape[0]).tocsc()
    # A ghost's column moves onto its parent's (times sign); its offset becomes a source.
    fold = sp.lil_matrix((points.shape[0], n))
    fold[np.arange(n), np.arange(n)] = 1.0
    source = np.zeros(points.shape[0])
    for k, (_, parent, sign, offset) in enumerate(ghost_list):
        fold[n + k, parent] = sign
        source[n + k] = offset
    dirichlet = sp.diags(np.r_[0.0, np.ones(n - 1)])
    meshfree = (dirichlet @ full @ fold.tocsr()).tocsr()
    g = dirichlet @ (full @ source)

    main = np.full(n, -2.0)
    upper = np.ones(n - 1)
    lower = np.ones(n - 1)
    lower[-1] = 2.0  # mirrored node: f_{n} = f_{n-2}
    fd = sp.diags([lower, main, upper], [-1, 0, 1], format="csr") / spacing**2
    return meshfree, g, (dirichlet @ fd).tocsr(), interp


def time_step(config, report, report_fd) -> float:
    """``dt``: given, or for the explicit scheme ``dt_safety`` of the smaller forward-Euler
    bound of the two operators (checked against it), 1 for the implicit one."""
    scene = config.scene
    dt = config.dt
    if dt is None:
        dt = 1.0 if scene.scheme == "implicit" else "auto"
    bound = min(report.dt_max, report_fd.dt_max)
    if dt == "auto":
        dt = scene.dt_safety * bound if scene.scheme == "explicit" else 1.0
    if scene.scheme == "explicit" and dt > bound:
        raise ConfigError(
            f"dt = {dt:g} is not allowed for scene.scheme = 'explicit': above the stability "
            f"bound dt <= {bound:.4g} (meshfree {report.dt_max:.4g}, finite differences "
            f"{report_fd.dt_max:.4g}); use dt=auto or a smaller dt"
        )
    return dt


def run(config) -> xr.Dataset:
    scene = config.scene
    spacing = config.particles.spacing or DEFAULT_SPACING
    n = int(round(scene.length / spacing)) + 1
    x = np.linspace(0.0, scene.length, n)[:, None]
    meshfree, source, fd, interp = operators(config, x, spacing)

    report = forward_euler_report(scene.diffusivity * meshfree[1:, 1:])
    report_fd = forward_euler_report(scene.diffusivity * fd[1:, 1:])
    log.info("meshfree operator: %s", report.describe())
    if scene.scheme == "explicit" and report.growing:
        raise ConfigError(f"scene.scheme = 'explicit' is not allowed with kernel "
                          f"{config.kernel.family}: {report.describe()}")
    dt = time_step(config, report, report_fd)
    t_end = config.t_end if config.t_end is not None else max(scene.snapshot_times)
    times = sorted({float(t) for t in scene.snapshot_times if t <= t_end} | {float(t_end)})

    f0 = np.zeros(n)
    f0[0] = scene.left_value
    f, steps = linear.diffusion(meshfree, source, f0, dt, times, scene.scheme, scene.diffusivity)
    f_fd, _ = linear.diffusion(fd, np.zeros(n), f0, dt, times, scene.scheme, scene.diffusivity)
    f_exact = np.array([bar_diffusion(x[:, 0], t, scene.length, scene.diffusivity,
                                      scene.left_value) for t in times])
    log.info("%d steps of dt = %g (%s)", steps, dt, scene.scheme)

    error = np.abs(f - f_exact).max(axis=1)
    error_fd = np.abs(f_fd - f_exact).max(axis=1)
    dims = ("time", "particle")
    ds = xr.Dataset(
        {
            "f": (dims, f, {"long_name": "meshfree solution", "units": "1"}),
            "f_exact": (dims, f_exact, {"long_name": "exact series solution", "units": "1"}),
            "f_fd": (dims, f_fd, {"long_name": "finite-difference solution", "units": "1"}),
            "max_abs_error": ("time", error, {"long_name": "max |f - f_exact|", "units": "1"}),
            "max_abs_error_fd": ("time", error_fd,
                                 {"long_name": "max |f_fd - f_exact|", "units": "1"}),
            "dt": ((), float(dt), {"long_name": "time step", "units": "1"}),
            "dt_bound": ((), report.dt_max,
                         {"long_name": "forward-Euler bound of the meshfree operator",
                          "units": "1"}),
            "dt_bound_fd": ((), report_fd.dt_max,
                            {"long_name": "forward-Euler bound of the FD operator",
                             "units": "1"}),
            "max_condition": ((), float(interp.condition.max()),
                              {"long_name": "largest local condition number", "units": "1"}),
        },
        coords={
            "time": ("time", np.array(times), {"long_name": "time", "units": "1"}),
            "x": ("particle", x[:, 0], {"long_name": "position", "units": "1"}),
        },
    )
    ds.attrs["scheme"] = scene.scheme
    ds.attrs["boundary"] = scene.boundary
    ds.attrs["steps"] = steps
    return ds
