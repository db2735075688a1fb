"""Marching a linear operator to given output times: the heat scene's forward Euler
(:func:`forward_euler`) and the 1D diffusion scene's explicit or implicit Euler
(:func:`diffusion`). The phase-field runs step through :mod:`sphpf.driver` instead; these
have no state beyond the field, so no checkpoints (a heat run takes seconds)."""

from __future__ import annotations

import logging

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from sphpf import NumericalError

log = logging.getLogger(__name__)


def forward_euler(matrix, T, dt: float, times: np.ndarray, every: int):
    """Forward Euler ``T += dt (matrix @ T)`` through ``times``; a last short step lands on
    each. ``matrix`` already carries D. Returns the fields at ``times`` and the step count."""
    frames = [T.copy()]
    t, steps = 0.0, 0
    for target in times[1:]:
        while target - t > 1e-9 * max(1.0, target):
            h = min(dt, target - t)
            T = T + h * (matrix @ T)
            t = target if h == target - t else t + h
            steps += 1
            if steps % every == 0:
                log.info("step %d, t = %.5g, T in [%.5g, %.5g]", steps, t, T.min(), T.max())
        if not np.isfinite(T).all():
            raise NumericalError(f"T is not finite at t = {t:.4g} after {steps} steps")
        frames.append(T.copy())
    return np.array(frames), steps


def diffusion(matrix, source, f, dt, times, scheme: str, diffusivity: float):
    """Step ``f_t = D (matrix f + source)`` through ``times`` by forward (``scheme =
    "explicit"``) or backward Euler (``"implicit"``, one LU factor per step length); a last
    short step lands on each one. Returns the fields at ``times`` and the step count."""
    n = f.shape[0]
    identity = sp.identity(n, format="csc")
    factors = {}
    frames = []
    t = 0.0
    steps = 0
    for target in times:
        while target - t > 1e-9 * max(1.0, target):
            h = min(dt, target - t)
            if scheme == "explicit":
                f = f + h * diffusivity * (matrix @ f + source)
            else:
                if h not in factors:
                    factors[h] = splu((identity - h * diffusivity * matrix).tocsc())
                f = factors[h].solve(f + h * diffusivity * source)
            t = target if h == target - t else t + h
            steps += 1
        frames.append(f.copy())
    return np.array(frames), steps
