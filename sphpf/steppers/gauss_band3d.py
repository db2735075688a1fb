"""The Gauss band of a 3D mesh (``narrow_band.refinement=gauss`` on a 3D geometry, issue 30):
psi on the Gauss points of the tetrahedra of ``particles=mesh``, T on their vertices, by the
2D Gauss band's stepper (:mod:`sphpf.steppers.gauss_band`: the five steps of section 3, the
bound measured on each band's active operator, the rows built for the points new to the band
and cached, U on the band, the shared or transferred latent heat, SSP stages, checkpoints)
with the 3D pieces:

- the cloud: the tetrahedra's Gauss points (:data:`sphpf.discretization.gauss_cloud.
  GAUSS_DEGREES_3D`), with the vertices under ``coupling=shared``, and the box's mirror
  ghosts (:func:`sphpf.discretization.gauss_cloud.mirror_ghosts`);
- the sets searched afresh at each rebuild (:class:`sphpf.discretization.gauss_band.
  SearchedMarks`: the definition; the 2D marks' updates are 2D loops);
- the step: Kobayashi's Eq. 29 in divergence form with Eq. 26's cubic anisotropy, or Karma
  and Rappel's (KR3) with (KR1c), on each point's row (:class:`sphpf.solvers.gauss_band3d.
  GaussBand3Solver`), under the cubic form's explicit bounds (:data:`sphpf.solvers.fd3d.
  DT_LIMITS`, as the 3D particles and the lattice band take them); the sets read the phase
  on [0, 1] (:func:`sphpf.solvers.band.phase_of`).
"""

from __future__ import annotations

import math

from sphpf.config import check_particle_count, fail
from sphpf.discretization import gauss_band as gb
from sphpf.discretization import gauss_cloud as gc
from sphpf.geometry.solids import AXIS_PLANE_DOMAINS
from sphpf.solvers.band import phase_of
from sphpf.solvers.fd3d import DT_LIMITS
from sphpf.solvers.gauss_band3d import GaussBand3Solver
from sphpf.solvers.sph_pfm3d import step_bounds3d
from sphpf.steppers.gauss_band import GaussBandStepper

#: a 3D cloud point's share of a run's peak memory (the rows, ghosts, sets and scratch of the
#: Gauss band; measured on the Kobayashi octants: 2.33, 5.35 and 8.68 GiB peak at 0.34, 1.15
#: and 2.2 million points, 3.9 KiB a point beyond 1.06 GiB), so that a cloud that cannot fit
#: is refused before it is built
BYTES_PER_POINT = 4096


def cubic_psi_dt_bound(band_laplacian_dt: float, params) -> float:
    """Eq. 29's explicit bound with the cubic flux (:func:`sphpf.models.kobayashi.
    explicit_dt_limits_cubic`) from the band operator's spectral radius ``2 / dt``."""
    rho = 2.0 / band_laplacian_dt if math.isfinite(band_laplacian_dt) else 0.0
    return DT_LIMITS[params.name](params, rho, math.sqrt(0.5 * rho))["phase_field"]


def check_gauss3d(config, params, domain_name: str) -> None:
    """What the 3D Gauss band takes besides the 2D one's keys, each refusal naming its key:
    the cubic anisotropy (mode 4), walls on axis planes, the 3D band's lattice-only coupling
    keys at their defaults."""
    nb = config.narrow_band
    refused = [
        (params.mode != 4, "model.mode", params.mode, "4 on the 3D Gauss band (the cubic "
         "anisotropy, Eq. 26 in 3D)"),
        (domain_name not in AXIS_PLANE_DOMAINS, "geometry", domain_name,
         f"one of {list(AXIS_PLANE_DOMAINS)} for the 3D Gauss band (its ghosts are mirror "
         "images across axis planes)"),
        (nb.fine_heat_feedback != "none", "narrow_band.fine_heat_feedback",
         nb.fine_heat_feedback, "none with narrow_band.refinement=gauss (the lattice band's)"),
        (nb.fine_heat_ring != "trilinear", "narrow_band.fine_heat_ring", nb.fine_heat_ring,
         "trilinear (unused) with narrow_band.refinement=gauss: its ring takes T by Eq. 34"),
        (config.solver.heat_substeps != 1, "solver.heat_substeps",
         config.solver.heat_substeps, "1 on the 3D Gauss band")]
    for bad, key, value, allowed in refused:
        if bad:
            fail(key, value, allowed)


class GaussBand3Stepper(GaussBandStepper):
    """The Gauss band on a 3D mesh (module docstring); its ``kind`` is the Gauss band's:
    probes read its fields as the 2D band's (:class:`sphpf.steppers.gauss_band.
    GaussBandFields`)."""

    marks_class = gb.SearchedMarks
    step_bounds = staticmethod(lambda ops, params, spectrum: step_bounds3d(params, spectrum))
    psi_bound = staticmethod(cubic_psi_dt_bound)

    def _cloud(self, config, disc) -> gc.GaussCloud:
        """The 2D stepper's cloud, refused (naming ``narrow_band.gauss_degree``) if its
        points would not fit in memory (:data:`BYTES_PER_POINT`)."""
        mesh, nb = disc.particles.mesh, self.nb
        if mesh is not None:
            shared = nb.coupling == "shared"
            degree = gc.pick_degree(mesh, nb.spacing, nb.gauss_degree, shared)
            count = len(mesh.tetrahedra) * gc.GAUSS_DEGREES_3D[degree] + \
                (len(mesh.nodes) if shared else 0)
            check_particle_count(count, "narrow_band.gauss_degree", degree, BYTES_PER_POINT)
        return super()._cloud(config, disc)

    def _band(self, psi):
        """The 2D stepper's sets, on the phase mapped onto [0, 1] (Karma-Rappel's phi: its
        ``(phi + 1) / 2``, as the lattice band's sets read it; Kobayashi's psi as it is)."""
        return super()._band(phase_of(psi, self.params.name))

    def solver_class(self, *args, **kwargs) -> GaussBand3Solver:
        """The 3D solver, its mirror planes the domain's box."""
        return GaussBand3Solver(*args, bbox=self.disc.domain.bbox, **kwargs)
