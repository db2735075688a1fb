"""The lattice anisotropy of the 3D band's stencils and the FD grids' Laplacians, from the
planar front's surface energy (issue 30's spurious eps4; no time stepping): for each
stencil and spacing the energies of the Karma-Rappel front (eps4 = 0) normal to <100>,
<110> and <111> (:func:`sphpf.discretization.band_stencil3d.front_energy`) and the eps4
they fit as the crystal's radii are fitted (:func:`~sphpf.discretization.band_stencil3d.
front_eps4`): in the sharp-interface limit the equilibrium crystal at input eps4 = 0 is the
Wulff shape of this energy, so the number is its spurious eps4. With eps4 = 0, W = W0 and
the flux A = 0, so only the Laplacian weights act on phi: the gradient rows play no part.

    python benchmarks/band3d_front_anisotropy.py

Writes ``benchmarks/results/band3d_front_anisotropy.md``: at 0.8 W0 the band's
isotropic_lap4 -1.70e-4 (its crystal in ``particles3d_anisotropy.py``: -1.65e-4), 7-point
-2.90e-3 (-2.85e-3), 19-point -8.0e-5 (-1.01e-4), plain +1.48e-3 (the particles' crystal
+1.42e-3); isotropic_lap4 falls as s^4 (16.5x from 0.8 to 0.4 W0), the 7-point grid as
s^2, isotropic_lap4_sextic as s^6 (-3.2e-5 at 0.8 W0, its crystal -2.1e-5).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_dir

import sphpf.run as entry
from sphpf.discretization.band_stencil3d import KINDS, front_eps4, lattice_stencil3d
from sphpf.solvers import fd3d
from sphpf.steppers.band_keys import band_kernel

RESULTS = Path(__file__).parent / "results"
SPACINGS = (0.8, 0.6, 0.4, 0.2)
# the band's stencil is built at 0.8 W0; in lattice units its weights are the same at any
# spacing (MLS-S4's interpolant scales with its support, kernel.h spacings)
BUILT_AT = 0.8


def band_laplacians() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each 3D band kind's Laplacian in lattice units (``s^2 L``) over its offsets: MLS-S4
    on the ball of 2.5 spacings, the benchmark's band (``narrow_band=fine_heat``)."""
    overrides = ["scene=kr_steady_tip", "geometry=octant", "solver=sph_pfm",
                 "particles=lattice", "kernel=mls_s4", "narrow_band=fine_heat",
                 f"narrow_band.spacing={BUILT_AT:g}", f"particles.spacing={2 * BUILT_AT:g}",
                 "cache.enabled=false"]
    with initialize_config_dir(config_dir=str(entry.CONF_DIR), version_base="1.3"):
        config = entry.to_config(compose(config_name="config", overrides=overrides))
    kernel = band_kernel(config)
    out = {}
    for kind in KINDS:
        stencil = lattice_stencil3d(kernel, BUILT_AT, 25, 25, kind)
        out[f"band {kind}"] = (stencil.ijk, BUILT_AT**2 * stencil.laplacian)
    return out


def grid_laplacians() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The FD grids' 7- and 19-point Laplacians (:data:`sphpf.solvers.fd3d.
    LAPLACIAN_WEIGHTS`: faces and edges) in lattice units."""
    offsets = np.array([o for o in np.ndindex(3, 3, 3)]) - 1
    order = np.abs(offsets).sum(axis=1)
    out = {}
    for points, (face, edge) in fd3d.LAPLACIAN_WEIGHTS.items():
        weights = np.where(order == 1, face, np.where(order == 2, edge, 0.0))
        keep = weights != 0.0
        out[f"FD {points}-point"] = (offsets[keep], weights[keep])
    return out


def main(argv: list[str]) -> None:
    start = time.perf_counter()
    stencils = {**grid_laplacians(), **band_laplacians()}
    lines = ["# Lattice anisotropy of the 3D Laplacians from the planar front's energy", "",
             "`python benchmarks/band3d_front_anisotropy.py`: eps4 of the front energies "
             "sigma<100>, <110>, <111> fitted as sigma_k = A (1 + eps4 c_k), c = (1, -1, "
             "-5/3) (the Karma-Rappel front at eps4 = 0, W0 = 1: the equilibrium crystal's "
             "spurious eps4 in the sharp-interface limit); the continuum sigma is 2 sqrt(2) "
             "/ 3 = 0.942809. Last column: the ratio from 0.8 to 0.4 W0 (s^2: 4, s^4: 16, "
             "s^6: 64).", "",
             "| Laplacian | " + " | ".join(f"eps4 at {s:g} W0" for s in SPACINGS)
             + " | sigma<100>, <110>, <111> at 0.8 W0 | 0.8 / 0.4 |",
             "|---|" + "---|" * (len(SPACINGS) + 2)]
    for name, (ijk, weights) in stencils.items():
        fits = {s: front_eps4(ijk, weights / s**2, s) for s in SPACINGS}
        values = [fits[s]["eps4"] for s in SPACINGS]
        sigma = ", ".join(f"{fits[0.8][k]:.6f}" for k in ("100", "110", "111"))
        lines.append(f"| {name} | " + " | ".join(f"{v:+.3e}" for v in values)
                     + f" | {sigma} | {fits[0.8]['eps4'] / fits[0.4]['eps4']:.1f} |")
        print(lines[-1], flush=True)
    lines += ["", f"{time.perf_counter() - start:.0f} s.", ""]
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "band3d_front_anisotropy.md").write_text("\n".join(lines))


if __name__ == "__main__":
    main(sys.argv[1:])
