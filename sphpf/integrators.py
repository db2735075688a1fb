"""Time integrators of the steppers (``solver.integrator``): explicit Euler and the strong-
stability-preserving Runge-Kutta methods of order 2 and 3 in Shu-Osher form (Shu & Osher,
J. Comput. Phys. 77, 1988; Gottlieb, Shu & Tadmor, SIAM Rev. 43, 2001), at a fixed step or
with the step chosen by an embedded pair (``dt=adaptive``, :class:`AdaptiveClock`).

Each stage is one forward Euler step of the stage before, so a stepper's own Euler step
(with its bulk shortcut, heat substeps and latent heat) is the only operator an integrator
needs; after stage ``k + 1`` the state is blended with the step's start,
``u <- w_k u^n + (1 - w_k) u``:

- ``ssprk2``: ``u1 = E(u^n)``, ``u^{n+1} = 1/2 u^n + 1/2 E(u1)``;
- ``ssprk3``: ``u1 = E(u^n)``, ``u2 = 3/4 u^n + 1/4 E(u1)``, ``u^{n+1} = 1/3 u^n + 2/3 E(u2)``.

Both are convex combinations of Euler steps (SSP coefficient 1): each is stable, and keeps
psi's range and the latent heat's balance (linear in the state), wherever explicit Euler is,
at the same dt, for 2 and 3 times its work.

Each has an embedded method of one order less in its own stages (:data:`EMBEDDED`), whose
difference from the step is the step's error estimate at no extra Euler step: ``ssprk2``'s
is Euler's ``u1`` (the Heun-Euler pair 2(1)); ``ssprk3``'s is ``1/2 u^n + 1/2 E(u1)``, Heun's
step, of the same first two stages (the pair 3(2)).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from sphpf import NumericalError

#: the blend weights w_k after each stage past the first (Euler: none)
SHU_OSHER = {"euler": (), "ssprk2": (0.5,), "ssprk3": (0.75, 1.0 / 3.0)}
ORDER = {"euler": 1, "ssprk2": 2, "ssprk3": 3}
#: the embedded solution of one order less: ``w u^n + (1 - w) u`` with ``u`` the state after
#: Euler stage ``k`` (before its blend), as ``(k, w)``
EMBEDDED = {"ssprk2": (1, 0.0), "ssprk3": (2, 0.5)}


def _no_scalars() -> list[float]:
    return []


def _set_no_scalars(values: list[float]) -> None:
    pass


def _all(arrays: list[np.ndarray]) -> list[np.ndarray]:
    return arrays


@dataclass(frozen=True)
class Stages:
    """What an integrator needs of a stepper: ``euler()``, one forward Euler step of its
    state at the step length of ``set_dt``; ``arrays()``, the state's arrays as they are
    now (a stepper may swap its buffers); ``refill()``, everything that follows from them
    (ghost values) after they were set from outside; ``scalars()`` / ``set_scalars``, the
    state's scalars that the step changes (the band's latent heat released);
    ``measured(arrays)``, the part of the arrays the error estimate compares (the band
    leaves out U's ring nodes, which each stage sets from T: values of T, not of U's state).
    """

    euler: Callable[[], None]
    arrays: Callable[[], list[np.ndarray]]
    refill: Callable[[], None]
    set_dt: Callable[[float], None]
    scalars: Callable[[], list[float]] = _no_scalars
    set_scalars: Callable[[list[float]], None] = _set_no_scalars
    measured: Callable[[list[np.ndarray]], list[np.ndarray]] = _all


def ssp_step(name: str, stages: Stages, start: list[np.ndarray] | None = None) -> float:
    """One step of the integrator ``name`` (module docstring), in place. ``start``: copies
    of ``stages.arrays()`` at the step's start, from a caller that keeps them (to take the
    step back) and wants the embedded pair's error estimate, the largest
    ``|u^{n+1} - u_low|`` over the arrays, returned (nan otherwise, and for Euler)."""
    weights = SHU_OSHER[name]
    if not weights:  # explicit Euler: the stepper's own step, bit for bit
        stages.euler()
        return math.nan
    estimate = start is not None
    if not estimate:
        start = [array.copy() for array in stages.arrays()]
    start_scalars = stages.scalars()
    low_stage, low_weight = EMBEDDED[name]
    stages.euler()
    low = _blended(stages.arrays(), start, low_weight) if estimate and low_stage == 1 \
        else None
    for stage, weight in enumerate(weights, start=2):
        stages.euler()
        if estimate and low_stage == stage:  # after this stage's Euler step, before its blend
            low = _blended(stages.arrays(), start, low_weight)
        for array, before in zip(stages.arrays(), start, strict=True):
            array += weight * (before - array)
        stages.set_scalars([now + weight * (before - now)
                            for now, before in zip(stages.scalars(), start_scalars,
                                                   strict=True)])
        stages.refill()
    if not estimate:
        return math.nan
    return max(float(np.max(np.abs(array - solution), initial=0.0)) for array, solution in
               zip(stages.measured(stages.arrays()), stages.measured(low), strict=True))


def _blended(arrays: list[np.ndarray], start: list[np.ndarray], weight: float) -> list:
    """``w u^n + (1 - w) u`` of each array, new arrays."""
    return [array + weight * (before - array) for array, before in zip(arrays, start,
                                                                         strict=True)]


class FixedClock:
    """A fixed step ``dt`` (``dt=auto`` or a number): ``t = steps dt``."""

    adaptive = False

    def __init__(self, integrator: str):
        self.integrator = integrator

    def step(self, stages: Stages, t_stop: float) -> None:
        ssp_step(self.integrator, stages)

    @staticmethod
    def time(steps: int, dt: float) -> float:
        return steps * dt

    @staticmethod
    def schedule_dt(dt: float) -> float:
        """The step the run's schedule counts in: the step."""
        return dt

    def state(self) -> dict[str, np.ndarray]:
        return {}

    def attrs(self) -> dict:
        return {"dt_mode": "fixed", "integrator_order": ORDER[self.integrator]}


# The step-size controller's constants (Hairer, Norsett & Wanner, Solving ODEs I, II.4):
# the next step is dt (SAFETY / error)^(1/q), q the embedded method's order plus one,
# never more than GROWTH nor less than SHRINK times the last.
SAFETY, GROWTH, SHRINK = 0.9, 2.0, 0.2


@dataclass
class AdaptiveClock:
    """``dt=adaptive``: each step's length from the embedded pair's error estimate, against
    ``tolerance`` (absolute, on every state array: psi and T or U), capped by ``dt_max`` (the
    fixed step of ``dt=auto``, under the stability bound: the SSP coefficient is 1). A step
    whose estimate is above the tolerance is taken back and tried again shorter (counted in
    ``rejected``); a step that would pass a record time ``t_stop`` ends on it. ``t``, the next
    trial ``dt`` and the counts are the state a checkpoint holds, so a resumed run takes the
    same steps."""

    integrator: str
    tolerance: float
    dt_max: float
    dt: float = math.nan  # the next trial step (the cap at the start)
    t: float = 0.0
    accepted: int = 0
    rejected: int = 0
    smallest: float = math.inf  # the shortest and longest accepted steps
    largest: float = 0.0
    adaptive: bool = field(default=True, init=False)

    def __post_init__(self):
        if self.integrator not in EMBEDDED:
            raise ValueError(f"dt=adaptive needs an embedded pair: solver.integrator = "
                             f"{self.integrator!r} has none (ssprk2 or ssprk3)")
        if math.isnan(self.dt):
            self.dt = self.dt_max

    def step(self, stages: Stages, t_stop: float) -> None:
        """One accepted step: as many trials as it takes (module and class docstrings)."""
        exponent = 1.0 / ORDER[self.integrator]  # 1 / (embedded order + 1)
        while True:
            dt = min(self.dt, self.dt_max)
            landing = self.t + dt >= t_stop - 1e-12 * t_stop
            if landing:
                dt = t_stop - self.t
            start = [array.copy() for array in stages.arrays()]
            start_scalars = stages.scalars()
            stages.set_dt(dt)
            error = ssp_step(self.integrator, stages, start) / self.tolerance
            factor = GROWTH if error == 0.0 else \
                min(GROWTH, max(SHRINK, SAFETY * error ** -exponent))
            if error <= 1.0:
                break
            for array, before in zip(stages.arrays(), start, strict=True):
                array[:] = before
            stages.set_scalars(start_scalars)
            stages.refill()
            self.rejected += 1
            self.dt = dt * factor
            if self.dt < 1e-12 * self.dt_max:
                raise NumericalError(
                    f"dt=adaptive: the step fell to {self.dt:.3g} at t = {self.t:.6g} "
                    f"(solver.tolerance = {self.tolerance:g} cannot be met)")
        self.t = t_stop if landing else self.t + dt
        self.accepted += 1
        self.smallest, self.largest = min(self.smallest, dt), max(self.largest, dt)
        # a step cut short to land on a record time says nothing against the trial before it
        self.dt = max(self.dt, dt * factor) if landing else dt * factor

    def time(self, steps: int, dt: float) -> float:
        return self.t

    def schedule_dt(self, dt: float) -> float:
        """The step the run's schedule counts in (its length and record times): the cap,
        ``dt=auto``'s step, so that records fall at the times of a ``dt=auto`` run."""
        return self.dt_max

    def state(self) -> dict[str, np.ndarray]:
        return {f"clock.{key}": np.array(getattr(self, key)) for key in
                ("dt", "dt_max", "t", "accepted", "rejected", "smallest", "largest")}

    def restore(self, state: dict[str, np.ndarray]) -> None:
        for key in ("dt", "dt_max", "t", "smallest", "largest"):
            setattr(self, key, float(state[f"clock.{key}"]))
        self.accepted, self.rejected = (int(state[f"clock.{key}"])
                                        for key in ("accepted", "rejected"))

    def attrs(self) -> dict:
        return {"dt_mode": "adaptive", "integrator_order": ORDER[self.integrator],
                "tolerance": float(self.tolerance),
                "accepted_steps": int(self.accepted), "rejected_steps": int(self.rejected),
                "dt_smallest": float(self.smallest), "dt_largest": float(self.largest)}


def fixed_dt(config):
    """The step a stepper sets up with: ``dt`` (else ``model.dt``); ``adaptive`` sets up at
    ``auto``'s, which caps its steps."""
    dt = config.dt if config.dt is not None else config.model.dt
    return "auto" if dt == "adaptive" else dt


def run_clock(config, dt_max: float, resume: dict | None = None):
    """The run's clock: :class:`AdaptiveClock` for ``dt=adaptive`` (restored from a
    checkpoint's ``resume``), :class:`FixedClock` else."""
    dt = config.dt if config.dt is not None else config.model.dt
    if dt != "adaptive":
        return FixedClock(config.solver.integrator)
    adaptive = AdaptiveClock(config.solver.integrator, float(config.solver.tolerance),
                             float(dt_max))
    if resume is not None:
        adaptive.restore(resume)
    return adaptive


def rkl2_coefficients(stages: int) -> list[tuple[float, float, float, float]]:
    """RKL2 super-time-stepping (Meyer, Balsara & Aslam, J. Comput. Phys. 257, 2014, Eqs.
    16-17) for ``u' = M(u)`` with ``stages`` = s >= 2 stages over a step ``tau``:
    ``Y_1 = Y_0 + mu~_1 tau M(Y_0)``,
    ``Y_j = mu_j Y_{j-1} + nu_j Y_{j-2} + (1 - mu_j - nu_j) Y_0 + mu~_j tau M(Y_{j-1})
    + gamma~_j tau M(Y_0)``, ``u^{n+1} = Y_s``: second order, stable (and damping) for a
    step up to ``(s^2 + s - 2) / 4`` times forward Euler's bound. Returns ``(mu, nu,
    mu~, gamma~)`` of stages 1..s (stage 1: ``(0, 0, mu~_1, 0)``)."""
    if stages < 2:
        raise ValueError(f"RKL2 needs at least 2 stages, not {stages}")
    w1 = 4.0 / (stages**2 + stages - 2)

    def b(j: int) -> float:
        return 1.0 / 3.0 if j <= 2 else (j * j + j - 2) / (2.0 * j * (j + 1))

    coefficients = [(0.0, 0.0, b(1) * w1, 0.0)]
    for j in range(2, stages + 1):
        mu = (2 * j - 1) / j * b(j) / b(j - 1)
        nu = -(j - 1) / j * b(j) / b(j - 2)
        coefficients.append((mu, nu, mu * w1, -(1.0 - b(j - 1)) * mu * w1))
    return coefficients


def rkl2_stages(substeps: int) -> int:
    """The fewest RKL2 stages whose step, ``(s^2 + s - 2) / 4`` Euler bounds, covers
    ``substeps`` forward Euler substeps at the bound (0: none fewer than ``substeps``, so
    sub-cycling is as cheap: up to 5 substeps, RKL2 needs as many stages)."""
    stages = 2
    while (stages * stages + stages - 2) / 4.0 < substeps:
        stages += 1
    return stages if stages < substeps else 0
