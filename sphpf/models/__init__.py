"""Phase-field models: one module per model, plain functions and a frozen parameter dataclass.

A model module fills the same small contract, so that a solver (the finite-difference baseline
in :mod:`sphpf.solvers.fd`, the particle solver) can use it without a class hierarchy:

``FIELDS``
    Names of the fields the model evolves, e.g. ``("psi", "T")``.
``<Model>Params``
    A frozen dataclass of the model's parameters, validated on construction
    (:class:`sphpf.ConfigError`, a ``ValueError``, naming the field).
pointwise right-hand-side pieces
    Scalar ``@numba.njit(inline='always')`` functions that any solver's kernel calls once its
    spatial operators are evaluated (for Kobayashi: ``driving_force``, ``anisotropy``,
    ``reaction``, ``conductivity``, ``phase_field_increment``, ``temperature_increment``).
``explicit_dt_limits(params, laplacian_radius, gradient_radius)``
    The explicit-Euler stable time steps given the spectral radii of the solver's discrete
    Laplacian and first derivative, so that each discretization supplies only its own radii.

Models register below by name (``model=<name>``), name -> parameter dataclass; the config
schema ``model.*`` is generated from its fields (:data:`sphpf.config.MODEL_SCHEMAS`). Adding a
model is one module with the names above, one line here and one file ``conf/model/<name>.yaml``
(whose defaults list names the schema ``base_<name>``).

A parameter dataclass names its model (``name``, a ``ClassVar``, not a config field): the
solvers pick their per-model kernels by it.

Models: :mod:`sphpf.models.kobayashi` (Kobayashi 1993, the paper's Eqs. 23-33);
:mod:`sphpf.models.karma_rappel` (Karma & Rappel 1998, PFHub benchmark 3).
"""

from __future__ import annotations

from sphpf.models.karma_rappel import KarmaRappelParams
from sphpf.models.kobayashi import KobayashiParams

MODELS: dict[str, type] = {
    "kobayashi": KobayashiParams,
    "karma_rappel": KarmaRappelParams,
}
