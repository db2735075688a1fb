import os

# Multi-threaded OpenBLAS slows scipy's small dense work badly on a loaded 2-core machine.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
# no background compiler beside each test's run (sphpf.precompile): on an empty cache every
# early test would start one; tests/test_precompile.py turns it on where it tests it
os.environ["SPHPF_PRECOMPILE"] = "0"

import importlib.util
from pathlib import Path

import numpy as np
import pytest

REPORTS = Path(__file__).parents[1] / "reports"


def report_module(name: str):
    """The report script ``reports/<name>.py`` as a module (reports are scripts, not a
    package)."""
    spec = importlib.util.spec_from_file_location(f"report_{name}", REPORTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def jittered_lattice(n: int = 15, jitter: float = 0.3, seed: int = 0, dim: int = 2):
    """n^dim particles on [0, 1]^dim, each moved by up to ``jitter`` spacings (fixed seed)."""
    spacing = 1.0 / (n - 1)
    axes = np.meshgrid(*[np.linspace(0.0, 1.0, n)] * dim, indexing="ij")
    points = np.column_stack([a.ravel() for a in axes])
    rng = np.random.default_rng(seed)
    return points + rng.uniform(-jitter, jitter, points.shape) * spacing, spacing


def bare_cloud_h(name: str) -> float:
    """Support radius (in spacings) of ``name`` on a particle cloud without ghosts, edges
    and corners included: the family's default, except rbf_phs, whose degree-3 and 4 bases
    (10 and 15 terms) a corner's quarter of its default stencil cannot hold once jittered
    (9 points at radius 3, 20 at 4.5 on the 30 % jittered lattice); a run's ghosts fill its
    stencils instead."""
    from sphpf.approx import FAMILIES

    return 4.5 if name == "rbf_phs" else FAMILIES[name].default_h


@pytest.fixture(scope="session")
def jittered():
    return jittered_lattice()


# Spacings and builder arguments of the geometry / boundary tests.
SPACING = {
    "square": 0.1,
    "disk": 0.1,
    "square_with_hole": 0.1,
    "spline_with_cavity": 0.1,
    "bar": 0.5,
    "box": 0.05,
    "sphere": 0.1,
    "box_with_sphere_hole": 0.1,
    "octant": 0.05,
}
DISTRIBUTION_ARGS = {
    "lattice": {},
    "mesh": {},
    "random": {"seed": 3},
    "jittered": {"seed": 3, "jitter": 0.3},
}


def build_distribution(distribution: str, domain, spacing: float):
    """A particle set of one of DISTRIBUTION_ARGS' distributions ("jittered" is random)."""
    from sphpf.particles import DISTRIBUTIONS

    name = "random" if distribution == "jittered" else distribution
    return DISTRIBUTIONS[name](domain, spacing, **DISTRIBUTION_ARGS[distribution])


# The tests' base: the square, lattice particles and psi on every particle (the default job
# is the disk with mesh particles and the narrow band, which most tests do not want).
SQUARE_LATTICE = ("geometry=square", "particles=lattice", "narrow_band=off")


def composed(*overrides, base=SQUARE_LATTICE):
    """The validated-schema config of ``python -m sphpf.run <base> <overrides>``; a group of
    ``base`` that the overrides set themselves is left out."""
    from hydra import compose, initialize_config_dir

    import sphpf.run as entry

    named = {item.split("=", 1)[0] for item in overrides}
    extra = [item for item in base if item.split("=", 1)[0] not in named]
    if not any(name.startswith("cache.") for name in named):
        # tests build afresh and write nothing under outputs/ unless they test the cache
        extra.append("cache.enabled=false")
    with initialize_config_dir(config_dir=str(entry.CONF_DIR), version_base="1.3"):
        return entry.to_config(compose(config_name="config", overrides=[*extra, *overrides]))
