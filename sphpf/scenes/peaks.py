"""Scene ``peaks`` (paper section 4.1, Figs. 9-11): interpolants and their first
derivatives on the peaks function over [-3, 3]^2; no time loop.

Writes the relative errors of Eq. 95 for f, df/dx and df/dy (gradients in the difference
form of Eq. 19) and the build time of the interpolants.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np
import xarray as xr

from sphpf import ConfigError
from sphpf.approx import FAMILIES, build_interpolants
from sphpf.exact import peaks, peaks_gradient
from sphpf.lattice import square_lattice
from sphpf.operators import gradient, interpolate

log = logging.getLogger(__name__)


@dataclass
class PeaksScene:
    name: str = "peaks"
    half_width: float = 3.0  # the domain is [-half_width, half_width]^2


def validate(config) -> None:
    if not config.scene.half_width > 0:
        raise ConfigError(f"scene.half_width = {config.scene.half_width!r} is not allowed: "
                          "must be > 0")
    if config.particles.spacing is not None:
        raise ConfigError("particles.spacing is not used by scene=peaks: set particles.n "
                          "(particles per side) instead")


def relative_error(exact: np.ndarray, approx: np.ndarray) -> float:
    """Eq. 95."""
    return float(np.sqrt(np.sum((exact - approx) ** 2) / np.sum(exact**2)))


def build(config, points, spacing):
    kernel = config.kernel
    return build_interpolants(
        kernel.family, points, points, kernel.h * spacing,
        volume=np.full(points.shape[0], spacing**2), gamma=kernel.gamma,
        degree=kernel.degree, power=kernel.power, max_condition=kernel.max_condition,
        max_reproduction_error=kernel.max_reproduction_error,
    )


def run(config) -> xr.Dataset:
    scene, kernel, particles = config.scene, config.kernel, config.particles
    lower, upper = -scene.half_width, scene.half_width
    n = particles.n
    spacing = (upper - lower) / (n - 1)
    points = square_lattice(lower, upper, n, particles.jitter, particles.seed)
    # Warm-up on a tiny lattice so build_seconds measures the build, not Numba's JIT
    # compilation or cache load.
    build(config, square_lattice(lower, upper, 7), (upper - lower) / 6)
    start = time.perf_counter()
    interp = build(config, points, spacing)
    build_seconds = time.perf_counter() - start
    log.info("%s: %d particles, %d pairs, built in %.3f s", kernel.family, len(points),
             len(interp.indices), build_seconds)

    f = peaks(points[:, 0], points[:, 1])
    dfdx, dfdy = peaks_gradient(points[:, 0], points[:, 1])
    grad = np.empty((2, len(points)))
    gradient(f, interp.indptr, interp.indices, interp.dN, grad)
    f_approx = np.empty(len(points))
    interpolate(f, interp.indptr, interp.indices, interp.N, f_approx)

    scalars = {
        "rel_error_dfdx": (relative_error(dfdx, grad[0]), "relative error of df/dx (Eq. 95)"),
        "rel_error_dfdy": (relative_error(dfdy, grad[1]), "relative error of df/dy (Eq. 95)"),
        "rel_error_f": (relative_error(f, f_approx), "relative error of f (Eq. 95)"),
        "build_seconds": (build_seconds, "wall time of neighbour search and interpolants"),
        "n_particles": (len(points), "number of particles"),
        "spacing": (spacing, "particle spacing"),
        "support_radius": (interp.h, "support radius h"),
        "mean_neighbors": (len(interp.indices) / len(points), "mean support size"),
        "max_condition": (float(interp.condition.max()), "largest local condition number"),
        "max_reproduction_error": (
            float(interp.reproduction_error.max()), "worst polynomial reproduction error"),
    }
    units = {"build_seconds": "s", "spacing": "1", "support_radius": "1"}
    ds = xr.Dataset(
        {name: ((), value, {"long_name": text, "units": units.get(name, "1")})
         for name, (value, text) in scalars.items()}
    )
    ds.attrs["kernel_label"] = FAMILIES[kernel.family].label
    return ds
