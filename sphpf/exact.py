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
