"""The narrow-band steppers' checkpoint, shared by the 2D lattice band
(:class:`sphpf.solvers.band.BandStepper`) and the 3D one
(:class:`sphpf.solvers.band3d.Band3Stepper`): the same fields and clock, the same
refusal of a state of another shape."""

from __future__ import annotations

import numpy as np


def band_state(stepper) -> dict[str, np.ndarray]:
    """A band stepper's checkpoint (2D :class:`sphpf.solvers.band.BandStepper`, 3D
    :class:`sphpf.solvers.band3d.Band3Stepper`): psi and T as the stepper holds them, the
    step count, the time steps and their substeps, the latent heat released, U on the band
    where it is stepped there."""
    return {"psi": stepper.psi, "T": stepper.T, "steps": np.array(stepper.steps),
            "dt_psi": np.array(stepper.dt_psi), "substeps": np.array(stepper.substeps),
            "dt": np.array(stepper.dt), "heat_substeps": np.array(stepper.heat_substeps),
            "latent_released": np.array(stepper.latent_released),
            **({"U_fine": stepper.U_fine} if stepper.U_fine is not None else {})}


def restore_band_state(stepper, state: dict[str, np.ndarray]) -> None:
    """Continue ``stepper`` from :func:`band_state` (of a stepper on the same lattice and
    particles; a field of another shape is refused)."""
    for name in ("psi", "T"):
        if state[name].shape != getattr(stepper, name).shape:
            raise ValueError(f"a state with {name} of shape {state[name].shape} does not "
                             f"fit {getattr(stepper, name).shape}")
    stepper.psi[:] = state["psi"]
    stepper.T[:] = state["T"]
    stepper.steps = int(state["steps"])
    stepper.dt_psi, stepper.substeps = float(state["dt_psi"]), int(state["substeps"])
    stepper.dt, stepper.heat_substeps = float(state["dt"]), int(state["heat_substeps"])
    stepper.latent_released = float(state["latent_released"])
    if stepper.U_fine is not None:
        stepper.U_fine[:] = state["U_fine"]
