"""Scene ``peaks`` (paper section 4.1, Figs. 9-11): interpolants and their first
derivatives on the peaks function over [-3, 3]^2; no time loop.

Writes the relative errors of Eq. 95 for f, df/dx and df/dy (gradients in the difference
form of Eq. 19) and the build time of the interpolants.

On a 3D geometry (``geometry=box``: the dimension is the geometry's; the cube is still
``[-half_width, half_width]^3`` with ``particles.n`` per side) the function is
:func:`sphpf.exact.peaks3d`, and the errors are those of f, the three derivatives and the
corrected Laplacian (:func:`sphpf.operators.laplacian_weights`) over the inner cube
``|x_k| <= 2/3 half_width`` (``INNER``): the same region at every n, clear of the faces'
one-sided stencils (a boundary question, not the family's) while ``h <= half_width / 3``.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np
import xarray as xr

from sphpf import ConfigError
from sphpf.approx import FAMILIES, build_interpolants
from sphpf.budget import bytes_per_particle
from sphpf.config import check_particle_count
from sphpf.exact import peaks, peaks3d, peaks3d_gradient, peaks3d_laplacian, peaks_gradient
from sphpf.geometry import dimension
from sphpf.lattice import cube_lattice, square_lattice
from sphpf.operators import gradient, interpolate, laplacian, laplacian_weights

log = logging.getLogger(__name__)

INNER = 2.0 / 3.0  # 3D errors: over |x_k| <= INNER * half_width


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
    if dimension(getattr(config.geometry, "name", None)) == 3:
        n, h = config.particles.n, config.kernel.h
        if not (isinstance(n, int) and n - 1 >= 6 * h):
            raise ConfigError(f"particles.n = {n!r} is not allowed in 3D: at least 6 kernel.h "
                              f"+ 1 = {int(np.ceil(6 * h)) + 1} per side, so that the inner "
                              "cube's stencils stay clear of the faces")
        check_particle_count(float(n) ** 3, "particles.n", n, bytes_per_particle(h, 3))


def relative_error(exact: np.ndarray, approx: np.ndarray) -> float:
    """Eq. 95."""
    return float(np.sqrt(np.sum((exact - approx) ** 2) / np.sum(exact**2)))


def build(config, points, spacing):
    kernel = config.kernel
    return build_interpolants(
        kernel.family, points, points, kernel.h * spacing,
        volume=np.full(points.shape[0], spacing ** points.shape[1]), gamma=kernel.gamma,
        degree=kernel.degree, power=kernel.power, max_condition=kernel.max_condition,
        max_reproduction_error=kernel.max_reproduction_error,
    )


def run(config) -> xr.Dataset:
    scene, kernel, particles = config.scene, config.kernel, config.particles
    lower, upper = -scene.half_width, scene.half_width
    n = particles.n
    spacing = (upper - lower) / (n - 1)
    three_d = dimension(getattr(config.geometry, "name", None)) == 3  # a library Config: None
    lattice = cube_lattice if three_d else square_lattice
    points = lattice(lower, upper, n, particles.jitter, particles.seed)
    # Warm-up on a tiny lattice so build_seconds measures the build, not Numba's JIT
    # compilation or cache load.
    build(config, lattice(lower, upper, 7), (upper - lower) / 6)
    start = time.perf_counter()
    interp = build(config, points, spacing)
    build_seconds = time.perf_counter() - start
    log.info("%s: %d particles, %d pairs, built in %.3f s", kernel.family, len(points),
             len(interp.indices), build_seconds)

    if points.shape[1] == 3:
        return _dataset_3d(config, points, interp, build_seconds, spacing)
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
        **_build_scalars(points, interp, build_seconds, spacing),
    }
    return _dataset(config, scalars)


def _build_scalars(points, interp, build_seconds: float, spacing: float) -> dict:
    """What the build was: its time, the particles, the stencils and their conditioning."""
    return {
        "build_seconds": (build_seconds, "wall time of neighbour search and interpolants"),
        "n_particles": (len(points), "number of particles"),
        "spacing": (spacing, "particle spacing"),
        "support_radius": (interp.h, "support radius h"),
        "mean_neighbors": (len(interp.indices) / len(points), "mean support size"),
        "max_condition": (float(interp.condition.max()), "largest local condition number"),
        "max_reproduction_error": (
            float(interp.reproduction_error.max()), "worst polynomial reproduction error"),
    }


def _dataset(config, scalars: dict) -> xr.Dataset:
    units = {"build_seconds": "s", "spacing": "1", "support_radius": "1"}
    ds = xr.Dataset(
        {name: ((), value, {"long_name": text, "units": units.get(name, "1")})
         for name, (value, text) in scalars.items()}
    )
    ds.attrs["kernel_label"] = FAMILIES[config.kernel.family].label
    return ds


def _dataset_3d(config, points, interp, build_seconds, spacing) -> xr.Dataset:
    """Eq. 95's errors of f, grad f and the corrected Laplacian of peaks3d, away from the
    faces."""
    f, exact_gradient, exact_laplacian = peaks3d(points), peaks3d_gradient(points), \
        peaks3d_laplacian(points)
    grad, f_approx, lap = np.empty((3, len(points))), np.empty(len(points)), \
        np.empty(len(points))
    gradient(f, interp.indptr, interp.indices, interp.dN, grad)
    interpolate(f, interp.indptr, interp.indices, interp.N, f_approx)
    weights = laplacian_weights(points, points, interp, config.kernel.laplacian)
    laplacian(f, interp.indptr, interp.indices, weights, lap)
    inner = np.all(np.abs(points) <= INNER * config.scene.half_width * (1 + 1e-12), axis=1)
    scalars = {
        f"rel_error_df{axis}": (relative_error(exact_gradient[k, inner], grad[k, inner]),
                                f"relative error of df/d{axis} (Eq. 95), inner cube")
        for k, axis in enumerate("xyz")
    }
    scalars.update({
        "rel_error_gradient": (relative_error(exact_gradient[:, inner], grad[:, inner]),
                               "relative error of grad f (Eq. 95, all three), inner cube"),
        "rel_error_laplacian": (relative_error(exact_laplacian[inner], lap[inner]),
                                f"relative error of the {config.kernel.laplacian} Laplacian "
                                "(Eq. 95), inner cube"),
        "rel_error_f": (relative_error(f, f_approx), "relative error of f (Eq. 95)"),
        "n_inner": (int(inner.sum()), "particles in the inner cube the errors cover"),
        **_build_scalars(points, interp, build_seconds, spacing),
    })
    return _dataset(config, scalars)
