"""The finite-difference baseline as one plain function (:func:`run_fd`): explicit steps of
:mod:`sphpf.solvers.fd` with the diagnostics recorded every ``record_every`` steps and the
blow-up guard, for benchmarks and tests that call the baseline without a config (the
converged FD reference of ``benchmarks/fd_study.py``). Runs (``solver=fd``) go through the
driver's ``grid`` stepper (:mod:`sphpf.steppers.grid`), which checkpoints and stops on
request; this function does neither.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from sphpf import ConfigError
from sphpf.diagnostics import arm_count, isocontour, solid_fraction, tip_distance_grid
from sphpf.models.kobayashi import KobayashiParams
from sphpf.solvers.fd import (
    PSI_RANGE,
    BlowUpError,
    Grid,
    State,
    check_dt,
    check_laplacian,
    new_state,
    step,
)
from sphpf.solvers.fd_initial import circular_seed


@dataclass
class FDResult:
    """Recorded diagnostics (one entry per record step) and the final fields.

    ``tip_arms[k, a]`` is arm ``a``'s tip distance (direction ``theta0 + 2 pi a / mode``) at
    record ``k``; ``tip_distance`` its max over arms; ``arm_count`` the arms counted on the
    psi = 0.5 contour (-1 without a centre). ``wall_gap`` is the smallest distance of
    the psi = 0.5 contour to a wall. ``psi``, ``T`` are the final interior fields (ny, nx) at
    ``grid.x``, ``grid.y``; ``snapshots`` maps a step to a copy of psi at that step;
    ``completed`` is False when the blow-up guard stopped the run.
    """

    grid: Grid
    params: KobayashiParams
    dt: float
    laplacian: int
    centre: tuple[float, float] | None
    steps: np.ndarray
    time: np.ndarray
    solid_fraction: np.ndarray
    tip_distance: np.ndarray
    tip_arms: np.ndarray
    arm_count: np.ndarray
    wall_gap: np.ndarray
    psi_min: np.ndarray
    psi_max: np.ndarray
    psi: np.ndarray
    T: np.ndarray
    wall_time_s: float
    completed: bool = True
    snapshots: dict[int, np.ndarray] = field(default_factory=dict)


def run_fd(params: KobayashiParams, nx: int, ny: int, dx: float, dt: float, steps: int,
           laplacian: int = 9, record_every: int = 100, *, x0: float = 0.0, y0: float = 0.0,
           psi0: np.ndarray | None = None, T0: np.ndarray | None = None,
           centre: tuple[float, float] | None = None, seed_radius: float = 0.1,
           progress: Callable[[dict], None] | None = None,
           snapshot_steps: tuple[int, ...] = (), enforce_stable_dt: bool = True) -> FDResult:
    """Run the FD baseline and record diagnostics every ``record_every`` steps.

    Parameters
    ----------
    params
        Kobayashi parameters (Eqs. 25-32).
    nx, ny, dx, x0, y0
        The grid: ``nx x ny`` cells of side ``dx`` from ``(x0, y0)``.
    dt, steps
        Explicit time step and number of steps.
    laplacian
        5 or 9: stencil of ``div(eps^2 grad psi)`` and ``div(k grad T)``.
    record_every
        Record cadence in steps (step 0 and the last step are always recorded).
    psi0, T0
        Initial fields (ny, nx); default a sharp seed of ``seed_radius`` at ``centre`` (the
        domain's centre) in the melt at ``T = T_EQ - undercooling``.
    centre
        Centre of the tip rays; without it and with a given ``psi0`` no tip is recorded.
    progress
        Called with each record (a dict of its scalars).
    snapshot_steps
        Steps at which a copy of the interior psi is kept (``FDResult.snapshots``).
    enforce_stable_dt
        Refuse a dt at or above the explicit limit (:func:`check_dt`); off only to show an
        instability (the blow-up guard still stops the run).

    Returns
    -------
    FDResult

    Raises
    ------
    sphpf.ConfigError
        Unstable dt, bad grid or bad initial field shapes.
    BlowUpError
        At a record with a NaN, psi outside ``PSI_RANGE`` or T more than ``latent_heat + 1``
        outside its initial range: names the step and position; ``.result``: the records.
    """
    if not isinstance(params, KobayashiParams):
        raise ConfigError(f"run_fd records Kobayashi's diagnostics; model {params.name!r} is "
                          "stepped by sphpf.solvers.fd.step (scene=pfhub_bm3)")
    check_laplacian(laplacian)
    if steps < 0 or record_every < 1:
        raise ConfigError(f"need steps >= 0 and record_every >= 1, got {steps}, {record_every}")
    grid = Grid(nx, ny, float(dx), float(x0), float(y0))
    if enforce_stable_dt:
        check_dt(params, grid.dx, dt, laplacian)
    psi0, T0, centre = _initial_fields(grid, params, psi0, T0, centre, seed_radius)
    return _march(new_state(psi0, T0), grid, params, dt, steps, laplacian, record_every,
                  centre, progress, snapshot_steps, T0)


def _initial_fields(grid, params, psi0, T0, centre, seed_radius):
    """``(psi0, T0, centre)``: the given fields, or a sharp seed in the melt."""
    if psi0 is None:
        centre = grid.centre if centre is None else centre
        psi0 = circular_seed(grid.x, grid.y, centre, seed_radius)
    if T0 is None:
        T0 = np.full((grid.ny, grid.nx), params.T_melt)
    if np.shape(psi0) != (grid.ny, grid.nx):
        raise ConfigError(f"psi0 must have shape (ny, nx) = {(grid.ny, grid.nx)}, got "
                          f"{np.shape(psi0)}")
    return psi0, T0, centre


def _march(state, grid, params, dt, steps, laplacian, record_every, centre, progress,
           snapshot_steps, T0) -> FDResult:
    """:func:`run_fd`'s steps with their records, snapshots and blow-up guard."""
    # Latent heat moves T by at most latent_heat * |dpsi| <= latent_heat from its initial range
    # (maximum principle of the enthalpy); one more unit is slack for explicit over-shoots.
    T_range = (
        float(np.min(T0)) - params.latent_heat - 1.0,
        float(np.max(T0)) + params.latent_heat + 1.0,
    )

    records: list[dict] = []
    snapshots: dict[int, np.ndarray] = {}
    start = time.perf_counter()

    def finish(completed: bool) -> FDResult:
        result = _result(grid, params, dt, laplacian, centre, records, state, start, completed)
        result.snapshots = snapshots
        return result

    for n in range(steps + 1):
        if n in snapshot_steps and n not in snapshots:
            snapshots[n] = state.psi_interior.copy()
        if n % record_every == 0 or n == steps:
            record = _record(state, grid, params, centre)
            records.append(record)
            if progress is not None:
                progress(record)
            bad = _blow_up_location(state.psi_interior, state.T_interior, T_range)
            if bad is not None:
                j, i, what = bad
                position = (float(grid.x[i]), float(grid.y[j]))
                raise BlowUpError(
                    f"blow-up at step {state.step} (t = {state.t:.6g}): {what} at cell "
                    f"(i={i}, j={j}), x = {position[0]:.6g}, y = {position[1]:.6g}",
                    state.step,
                    position,
                    finish(False),
                )
        if n == steps:
            break
        step(state, params, grid.dx, dt, laplacian)
    return finish(True)


def _record(state: State, grid: Grid, params: KobayashiParams, centre) -> dict:
    psi = state.psi_interior
    finite = bool(np.all(np.isfinite(psi)))
    lines = isocontour(psi, grid.x, grid.y, 0.5) if finite else []
    points = np.concatenate(lines) if lines else np.empty((0, 2))
    if centre is not None and finite:
        tip, arms = tip_distance_grid(psi, grid.x, grid.y, centre, params.theta0, params.mode)
        n_arms = arm_count(points, centre) if len(points) else 0
    else:
        tip, arms, n_arms = math.nan, np.full(params.mode, math.nan), -1
    return {
        "step": state.step,
        "t": state.t,
        "solid_fraction": solid_fraction(psi, grid.dx**2),
        "tip_distance": tip,
        "tip_arms": arms,
        "arm_count": n_arms,
        "wall_gap": _wall_gap(points, grid),
        "psi_min": float(np.nanmin(psi)),
        "psi_max": float(np.nanmax(psi)),
    }


def _wall_gap(contour_points: np.ndarray, grid: Grid) -> float:
    """Smallest distance from the psi = 0.5 contour's vertices to a wall (nan without one)."""
    if len(contour_points) == 0:
        return math.nan
    x_min, x_max, y_min, y_max = grid.bounds
    x, y = contour_points[:, 0], contour_points[:, 1]
    gaps = np.minimum(np.minimum(x - x_min, x_max - x), np.minimum(y - y_min, y_max - y))
    return float(gaps.min())


def _blow_up_location(
    psi: np.ndarray, T: np.ndarray, T_range: tuple[float, float]
) -> tuple[int, int, str] | None:
    """The worst cell (a non-finite value first) outside PSI_RANGE or T_range, or None."""
    with np.errstate(invalid="ignore"):
        excess = np.maximum.reduce([
            PSI_RANGE[0] - psi, psi - PSI_RANGE[1], T_range[0] - T, T - T_range[1],
        ])  # fmt: skip
    excess = np.where(np.isfinite(psi) & np.isfinite(T), excess, np.inf)
    if not np.any(excess > 0):
        return None
    j, i = np.unravel_index(np.argmax(excess), excess.shape)
    what = (
        f"psi = {psi[j, i]:.6g}, T = {T[j, i]:.6g} (psi must stay in {PSI_RANGE}, "
        f"T in [{T_range[0]:.6g}, {T_range[1]:.6g}])"
    )
    return int(j), int(i), what


def _result(grid, params, dt, laplacian, centre, records, state, start, completed) -> FDResult:
    def column(key):
        return np.array([r[key] for r in records], dtype=float)

    return FDResult(
        grid=grid,
        params=params,
        dt=dt,
        laplacian=laplacian,
        centre=None if centre is None else (float(centre[0]), float(centre[1])),
        steps=np.array([r["step"] for r in records], dtype=np.int64),
        time=column("t"),
        solid_fraction=column("solid_fraction"),
        tip_distance=column("tip_distance"),
        tip_arms=np.array([r["tip_arms"] for r in records], dtype=float).reshape(
            len(records), params.mode
        ),
        arm_count=np.array([r["arm_count"] for r in records], dtype=np.int64),
        wall_gap=column("wall_gap"),
        psi_min=column("psi_min"),
        psi_max=column("psi_max"),
        psi=state.psi_interior.copy(),
        T=state.T_interior.copy(),
        wall_time_s=time.perf_counter() - start,
        completed=completed,
    )
