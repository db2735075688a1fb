"""Time integrators of the steppers (``solver.integrator``): explicit Euler and the strong-
stability-preserving Runge-Kutta methods of order 2 and 3 in Shu-Osher form (Shu & Osher,
J. Comput. Phys. 77, 1988; Gottlieb, Shu & Tadmor, SIAM Rev. 43, 2001).

Each stage is one forward Euler step of the stage before, so a stepper's own Euler step
(with its bulk shortcut, heat substeps and latent heat) is the only operator an integrator
needs; after stage ``k + 1`` the state is blended with the step's start,
``u <- w_k u^n + (1 - w_k) u``:

- ``ssprk2``: ``u1 = E(u^n)``, ``u^{n+1} = 1/2 u^n + 1/2 E(u1)``;
- ``ssprk3``: ``u1 = E(u^n)``, ``u2 = 3/4 u^n + 1/4 E(u1)``, ``u^{n+1} = 1/3 u^n + 2/3 E(u2)``.

Both are convex combinations of Euler steps (SSP coefficient 1): each is stable, and keeps
psi's range and the latent heat's balance (linear in the state), wherever explicit Euler is,
at the same dt, for 2 and 3 times its work.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

#: the blend weights w_k after each stage past the first (Euler: none)
SHU_OSHER = {"euler": (), "ssprk2": (0.5,), "ssprk3": (0.75, 1.0 / 3.0)}
ORDER = {"euler": 1, "ssprk2": 2, "ssprk3": 3}


def ssp_step(name: str, euler: Callable[[], None], arrays: Callable[[], list[np.ndarray]],
             after_blend: Callable[[], None], scalars: Callable[[], list[float]] | None = None,
             set_scalars: Callable[[list[float]], None] | None = None) -> int:
    """One step of the integrator ``name``: Euler stages by ``euler()``, each blend applied
    in place to ``arrays()`` (the state's arrays as they are after a stage: a stepper may
    swap its buffers) and to ``scalars()`` (set back by ``set_scalars``), then
    ``after_blend()`` (ghosts refilled). Returns the Euler stages taken."""
    weights = SHU_OSHER[name]
    if not weights:  # explicit Euler: the stepper's own step, bit for bit
        euler()
        return 1
    start = [array.copy() for array in arrays()]
    start_scalars = scalars() if scalars is not None else []
    euler()
    for weight in weights:
        euler()
        for now, before in zip(arrays(), start, strict=True):
            now += weight * (before - now)
        if scalars is not None:
            set_scalars([now + weight * (before - now)
                         for now, before in zip(scalars(), start_scalars, strict=True)])
        after_blend()
    return 1 + len(weights)
