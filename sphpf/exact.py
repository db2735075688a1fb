"""Exact solutions the scenes and tests compare against."""

from __future__ import annotations

import numpy as np


def peaks(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """MATLAB's peaks function (the intended Eq. 92; the printed one has sign typos)."""
    return (
        3.0 * (1.0 - x) ** 2 * np.exp(-(x**2) - (y + 1.0) ** 2)
        - 10.0 * (x / 5.0 - x**3 - y**5) * np.exp(-(x**2) - y**2)
        - np.exp(-((x + 1.0) ** 2) - y**2) / 3.0
    )


def peaks_gradient(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(df/dx, df/dy) of :func:`peaks`, differentiated by hand (Eqs. 93-94 corrected)."""
    e1 = np.exp(-(x**2) - (y + 1.0) ** 2)
    e2 = np.exp(-(x**2) - y**2)
    e3 = np.exp(-((x + 1.0) ** 2) - y**2)
    cubic = x / 5.0 - x**3 - y**5
    dfdx = (
        -6.0 * (1.0 - x) * e1
        - 6.0 * x * (1.0 - x) ** 2 * e1
        - 10.0 * (0.2 - 3.0 * x**2) * e2
        + 20.0 * x * cubic * e2
        + (2.0 / 3.0) * (x + 1.0) * e3
    )
    dfdy = (
        -6.0 * (1.0 - x) ** 2 * (y + 1.0) * e1
        + 50.0 * y**4 * e2
        + 20.0 * y * cubic * e2
        + (2.0 / 3.0) * y * e3
    )
    return dfdx, dfdy


# peaks3d's three terms P_k(x) exp(-|x - c_k|^2): their centres c_k (MATLAB's peaks with a
# z^5 beside its y^5 and every exponential given a -z^2).
PEAKS3D_CENTRES = ((0.0, -1.0, 0.0), (0.0, 0.0, 0.0), (-1.0, 0.0, 0.0))


def _peaks3d_terms(x: np.ndarray):
    """Per term: (P, grad P, lap P, d = x - c, exp(-|d|^2)) at ``(n, 3)`` points."""
    X, Y, Z = x.T
    zero, one = np.zeros_like(X), np.ones_like(X)
    polynomials = (
        (3.0 * (1.0 - X) ** 2, np.stack([-6.0 * (1.0 - X), zero, zero]), 6.0 * one),
        (-10.0 * (X / 5.0 - X**3 - Y**5 - Z**5),
         -10.0 * np.stack([0.2 - 3.0 * X**2, -5.0 * Y**4, -5.0 * Z**4]),
         -10.0 * (-6.0 * X - 20.0 * Y**3 - 20.0 * Z**3)),
        (-one / 3.0, np.stack([zero, zero, zero]), zero),
    )
    for (P, dP, lapP), centre in zip(polynomials, PEAKS3D_CENTRES, strict=True):
        d = (x - np.asarray(centre)).T
        yield P, dP, lapP, d, np.exp(-np.sum(d * d, axis=0))


def peaks3d(x: np.ndarray) -> np.ndarray:
    """A 3D peaks: ``3 (1-x)^2 e^{-x^2-(y+1)^2-z^2} - 10 (x/5 - x^3 - y^5 - z^5)
    e^{-x^2-y^2-z^2} - 1/3 e^{-(x+1)^2-y^2-z^2}`` at ``(n, 3)`` points."""
    return sum(P * e for P, _, _, _, e in _peaks3d_terms(x))


def peaks3d_gradient(x: np.ndarray) -> np.ndarray:
    """``(3, n)`` gradient of :func:`peaks3d`: per term ``(grad P - 2 d P) e``."""
    return sum((dP - 2.0 * d * P) * e for P, dP, _, d, e in _peaks3d_terms(x))


def peaks3d_laplacian(x: np.ndarray) -> np.ndarray:
    """Laplacian of :func:`peaks3d`: per term ``(lap P - 4 d . grad P + (4 |d|^2 - 6) P) e``."""
    return sum((lapP - 4.0 * np.sum(d * dP, axis=0) + (4.0 * np.sum(d * d, axis=0) - 6.0) * P)
               * e for P, dP, lapP, d, e in _peaks3d_terms(x))


def bar_diffusion(
    x: np.ndarray, t: float, length: float, diffusivity: float, left_value: float = 1.0
) -> np.ndarray:
    """Eqs. 96-98: f_t = D f_xx on [0, L], f(0) = f0, f_x(L) = 0, f(x, 0) = 0.

    ``f = f0 [1 - sum_k 4/((2k+1) pi) sin(l_k x) exp(-D l_k^2 t)]``, ``l_k = (2k+1) pi / (2L)``.
    At t = 0 the initial condition itself is returned (the series converges slowly there).
    """
    x = np.asarray(x, dtype=np.float64)
    if t <= 0.0:
        return np.where(x == 0.0, left_value, 0.0)
    f = np.ones_like(x)
    k = 0
    while True:
        lam = (2 * k + 1) * np.pi / (2.0 * length)
        decay = np.exp(-diffusivity * lam**2 * t)
        if decay < 1e-17 or k > 100_000:
            break
        f -= 4.0 / ((2 * k + 1) * np.pi) * np.sin(lam * x) * decay
        k += 1
    return left_value * f
