"""Initial phase fields on the FD baseline's cell-centred grid (:mod:`sphpf.solvers.fd`):
sharp or tanh seeds, unions of seeds, a perturbed planar front, from a signed distance."""

from __future__ import annotations

import numpy as np


def interface_profile(signed_distance: np.ndarray, width: float = 0.0) -> np.ndarray:
    """Phase field of a signed distance (negative inside the solid).

    ``width = 0`` gives a sharp 1/0 field (Kobayashi's seeds); ``width > 0`` the Allen-Cahn
    profile ``(1 - tanh(d / (2 width))) / 2``, which is stationary at m = 0 for
    ``width = sqrt(2) eps``.
    """
    d = np.asarray(signed_distance, dtype=float)
    if width == 0.0:
        return np.where(d < 0.0, 1.0, 0.0)
    return 0.5 * (1.0 - np.tanh(d / (2.0 * width)))


def circular_seed(
    x: np.ndarray, y: np.ndarray, centre: tuple[float, float], radius: float, width: float = 0.0
) -> np.ndarray:
    """psi (len(y), len(x)) of one disc of ``radius`` at ``centre`` (1 inside)."""
    X, Y = np.meshgrid(x, y)
    return interface_profile(np.hypot(X - centre[0], Y - centre[1]) - radius, width)


def multiple_seeds(
    x: np.ndarray,
    y: np.ndarray,
    centres: np.ndarray,
    radius: float | np.ndarray,
    width: float = 0.0,
) -> np.ndarray:
    """psi of several discs (the union: max over seeds); ``radius`` one or one per seed."""
    centres = np.atleast_2d(np.asarray(centres, dtype=float))
    radii = np.broadcast_to(np.asarray(radius, dtype=float), (len(centres),))
    X, Y = np.meshgrid(x, y)
    distance = np.full(X.shape, np.inf)
    for (cx, cy), r in zip(centres, radii, strict=True):
        distance = np.minimum(distance, np.hypot(X - cx, Y - cy) - r)
    return interface_profile(distance, width)


def planar_front(
    x: np.ndarray,
    y: np.ndarray,
    position: float,
    amplitude: float,
    seed: int,
    width: float = 0.0,
) -> np.ndarray:
    """psi of a solid slab ``x < position + noise(y)``, the noise uniform in +-amplitude.

    One random displacement per row, drawn from ``numpy.random.default_rng(seed)``.
    """
    rng = np.random.default_rng(seed)
    front = position + amplitude * rng.uniform(-1.0, 1.0, size=len(y))
    X = np.broadcast_to(np.asarray(x, dtype=float)[None, :], (len(y), len(x)))
    return interface_profile(X - front[:, None], width)
