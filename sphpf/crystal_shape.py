"""The effective anisotropy of a 3D crystal, read from its phi = 0 surface (issue 30, item 5).

The estimator. A crystal at equilibrium takes the Wulff shape of its surface energy, here
``a(n) = 1 - 3 eps4 + 4 eps4 (n_x^4 + n_y^4 + n_z^4)`` ((KR1c), n in the crystal's frame).
The Wulff surface is ``x(n) = R xi(n)``, ``xi = grad(|p| a(p / |p|))`` (the Cahn-Hoffman
vector); along the cube's symmetry directions ``xi`` is parallel to ``n`` and ``|xi| = a(n)``,
so the radii there are exactly, at any eps4 (no small-eps4 expansion),

    r<100> = R (1 + eps4),   r<110> = R (1 - eps4),   r<111> = R (1 - 5 eps4 / 3),

that is ``r_k = R (1 + eps4 c_k)``, ``c = (1, -1, -5/3)``. :func:`effective_eps4` measures
the mean radius ``r_k`` of each family (6 rays <100>, 12 <110>, 8 <111>; in a mirrored
domain a ray leaving it is read back across the mirror), fits ``r_k = A + B c_k`` by least
squares over the three families and returns ``eps4 = B / A``. A grid's anisotropy shows as
a shift of that number: the spurious anisotropy at input eps4 = 0, the effective eps4 at
input 0.0171.

Each radius is the last zero of phi along its ray from the crystal's centre. phi between
cells is a cubic spline of ``s = atanh(phi)`` (phi clipped to ``PHI_CLIP``; mirror
boundaries, ``scipy.ndimage`` mode ``reflect``, which is the mirrored cell-centred grid),
whose zero is found by Brent's method: ``s`` is linear across a planar tanh profile, the
diffuse interface of the Karma-Rappel model, so the interpolation error is that of a
nearly linear function, not of tanh's curvature: on the analytic crystal of
:func:`wulff_like_phi` (R = 14 W0, eps4 = 0.0171) the fitted eps4 is off by 4.5e-6 at
dx = 0.8 W0 and 1.1e-8 at 0.4 (the tests bound it by 1e-5 and 1e-7).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from scipy import ndimage
from scipy.optimize import brentq

#: phi is clipped to this before ``atanh`` (the bulk's s would be large and noisy).
PHI_CLIP = 0.995
#: ``a(n) / R - 1`` over eps4 along each family, ``c_k`` of the module docstring.
FAMILY_FACTORS = {"100": 1.0, "110": -1.0, "111": -5.0 / 3.0}


def symmetry_directions() -> dict[str, np.ndarray]:
    """The unit vectors of the cube's <100> (6), <110> (12) and <111> (8) directions."""
    families = {"100": [], "110": [], "111": []}
    for v in itertools.product((-1, 0, 1), repeat=3):
        nonzero = sum(abs(c) for c in v)  # 1, 2, 3: a <100>, <110>, <111> direction
        if nonzero:
            families[("100", "110", "111")[nonzero - 1]].append(v)
    return {key: np.array(vs, float) / np.linalg.norm(vs[0]) for key, vs in families.items()}


def cubic_a(n: np.ndarray, eps4: float) -> np.ndarray:
    """(KR1c) on unit vectors ``n`` (rows, crystal frame)."""
    return 1.0 - 3.0 * eps4 + 4.0 * eps4 * np.sum(n**4, axis=-1)


class ShapeSampler:
    """phi on a cell-centred grid (``phi[k, j, i]`` at ``origin + (i + 1/2, j + 1/2, k + 1/2)
    dx``) as a cubic spline of ``atanh(phi)`` with mirrored faces."""

    def __init__(self, phi: np.ndarray, origin, dx: float):
        s = np.arctanh(np.clip(phi, -PHI_CLIP, PHI_CLIP))
        self.coefficients = ndimage.spline_filter(s, order=3, mode="reflect")
        self.origin, self.dx = np.asarray(origin, float), float(dx)

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """``atanh(phi)`` at ``(m, 3)`` points (x, y, z)."""
        index = (np.atleast_2d(points) - self.origin) / self.dx - 0.5  # (x, y, z) -> (i, j, k)
        return ndimage.map_coordinates(self.coefficients, index[:, ::-1].T, order=3,
                                       mode="reflect", prefilter=False)

    def radius(self, centre: np.ndarray, direction: np.ndarray, r_max: float) -> float:
        """The last zero of phi on the ray ``centre + r direction``, ``0 < r < r_max``
        (sampled at a quarter cell, refined by Brent's method); nan without one."""
        r = np.arange(0.0, r_max, 0.25 * self.dx)
        s = self(centre + r[:, None] * direction)
        crossing = np.flatnonzero((s[:-1] > 0) & (s[1:] <= 0))
        if len(crossing) == 0:
            return math.nan
        k = crossing[-1]

        def along(radius):
            return float(self(centre + radius * direction)[0])
        return brentq(along, r[k], r[k + 1], xtol=1e-12 * self.dx)


def family_radii(phi: np.ndarray, origin, dx: float, centre=(0.0, 0.0, 0.0),
                 rotation: np.ndarray | None = None, r_max: float | None = None) -> dict:
    """The phi = 0 radius along every <100>, <110>, <111> ray of a crystal at ``centre``
    whose frame is ``rotation`` (lab vectors to crystal ones, as
    :func:`sphpf.solvers.fd3d.crystal_rotation`; None: the lab's): ``{family: radii}``.
    Rays run to ``r_max`` (default: on each axis the farther face, the smallest of these)."""
    rotation = np.eye(3) if rotation is None else np.asarray(rotation, float)
    sampler = ShapeSampler(phi, origin, dx)
    centre = np.asarray(centre, float)
    if r_max is None:  # to the farther face on each axis (the nearer may be a mirror plane;
        # past the farther one a ray would meet the crystal's mirror image)
        lower = np.asarray(origin, float)
        upper = lower + dx * np.array(phi.shape[::-1])
        r_max = float(np.min(np.maximum(centre - lower, upper - centre)))
    return {key: np.array([sampler.radius(centre, rotation.T @ d, r_max) for d in ds])
            for key, ds in symmetry_directions().items()}


def fit_eps4(radii: dict) -> dict:
    """Least squares ``r_k = A + B c_k`` over the families' mean radii (module docstring):
    ``eps4 = B / A``, ``R = A``, and each family's mean and spread (max - min)."""
    keys = list(FAMILY_FACTORS)
    means = np.array([np.mean(radii[k]) for k in keys])
    c = np.array([FAMILY_FACTORS[k] for k in keys])
    (A, B), *_ = np.linalg.lstsq(np.column_stack([np.ones(3), c]), means, rcond=None)
    out = {"eps4": float(B / A), "R": float(A)}
    for key, mean in zip(keys, means, strict=True):
        out[f"r{key}"] = float(mean)
        out[f"spread{key}"] = float(np.ptp(radii[key]))
    return out


def effective_eps4(phi: np.ndarray, origin, dx: float, centre=(0.0, 0.0, 0.0),
                   rotation: np.ndarray | None = None) -> dict:
    """The effective eps4 of the crystal phi (module docstring), with the fit's R and the
    families' radii (:func:`fit_eps4` of :func:`family_radii`)."""
    return fit_eps4(family_radii(phi, origin, dx, centre, rotation))


def wulff_like_phi(points: np.ndarray, R: float, eps4: float, W0: float = 1.0,
                   rotation: np.ndarray | None = None) -> np.ndarray:
    """An analytic crystal for tests: ``tanh((R a(n) - |x|) / (sqrt 2 W0))``, n = x / |x| in
    the crystal's frame. Along the symmetry directions its phi = 0 radius is the Wulff
    shape's, ``R a(n_k)``, exactly (elsewhere ``R a(n)`` differs from the Wulff surface at
    O(eps4^2), which the estimator does not read)."""
    rotation = np.eye(3) if rotation is None else np.asarray(rotation, float)
    r = np.linalg.norm(points, axis=1)
    n = (points @ rotation.T) / np.maximum(r, 1e-300)[:, None]
    return np.tanh((R * cubic_a(n, eps4) - r) / (math.sqrt(2.0) * W0))
