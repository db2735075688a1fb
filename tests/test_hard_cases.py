"""The particle solver on hard cases: irregular particles, a seed at a wall, seeds that merge,
dt at and over its bound, a deeper undercooling. Each run must finish with psi in
[-0.1, 1.1] and no NaN, or be refused before its first step with the number that refuses it.
"""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
from conftest import composed
from scipy.spatial import cKDTree

from sphpf import ConfigError, NumericalError
from sphpf.io import load
from sphpf.runner import run
from sphpf.solvers import sph_pfm

SPACING = 0.04
SMALL = ["geometry.length=1.2", f"particles.spacing={SPACING}", "t_end=0.03", "output.every=20"]


def seed_run(tmp_path, *overrides, scene="seed"):
    return load(run(composed(f"scene={scene}", *SMALL, *overrides), tmp_path))


def assert_sane(ds):
    assert ds.attrs["status"] == "completed"
    assert np.isfinite(ds.psi.values).all() and np.isfinite(ds.T.values).all()
    assert ds.psi_min.min() > -0.1 and ds.psi_max.max() < 1.1
    assert ds.solid_fraction[-1] > 2 * ds.solid_fraction[0]


def solid_components(ds, snapshot: int) -> int:
    """Connected pieces of psi >= 0.5 on the particles (neighbours within 1.5 spacings)."""
    x = np.column_stack([ds.x.values, ds.y.values])[ds.psi.values[snapshot] >= 0.5]
    pairs = cKDTree(x).query_pairs(1.5 * SPACING, output_type="ndarray")
    graph = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])),
                          shape=(len(x), len(x)))
    return csgraph.connected_components(graph, directed=False)[0]


@pytest.mark.parametrize("family", ["mls_s4", "rbf_ge"])
def test_jittered_particles_grow_the_same_seed(family, tmp_path):
    lattice = seed_run(tmp_path / "l", f"kernel={family}")
    jittered = seed_run(tmp_path / "j", f"kernel={family}", "particles.jitter=0.3")
    assert_sane(jittered)
    # the same physics on a 30 % disordered lattice: the solid grows by the same amount
    assert float(jittered.solid_fraction[-1]) == pytest.approx(
        float(lattice.solid_fraction[-1]), rel=0.05)


RANDOM_DRAW_0_DIFFERENCE = -0.0743  # MLS-S4, draw 0 against the lattice, t = 0.03


# Uniform random points come with near-coincident pairs: some draws give an operator with a
# growing mode (refused before any step), the others run, noisier than a lattice.
@pytest.mark.parametrize("family,draw,refusal", [
    ("mls_s4", 0, None),
    ("mls_s4", 1, "grow at any dt"),
    ("rbf_ge", 0, "grow at any dt"),
])
def test_uniform_random_particles_run_or_are_refused_before_a_step(family, draw, refusal,
                                                                   tmp_path, monkeypatch):
    random = (f"kernel={family}", "particles=random", "particles.jitter=null",
              f"particles.seed={draw}")
    if refusal is None:
        ds = seed_run(tmp_path / "r", *random)
        assert_sane(ds)
        lattice = seed_run(tmp_path / "l", f"kernel={family}")
        # the lattice run is the truth the random draw is read against: measured 0.34147
        # against 0.36888 at t = 0.03 (-7.43 %, the noisier particles' slower growth). The
        # stored difference to +-1 % of the solid fraction: a change of a few percent in
        # how random particles grow fails it (at 15 % anything but a halving passed).
        ratio = float(ds.solid_fraction[-1]) / float(lattice.solid_fraction[-1])
        assert ratio - 1 == pytest.approx(RANDOM_DRAW_0_DIFFERENCE, abs=0.01)
        return

    def no_steps(self):
        raise AssertionError("stepped an operator that was not trusted")

    monkeypatch.setattr(sph_pfm.Stepper, "step", no_steps)
    with pytest.raises(NumericalError, match=refusal):
        seed_run(tmp_path, *random)


# The lattice, the wall's ghosts and the seed are mirror-symmetric about y = 0.6: the arms
# along the wall agree to what the weights' round-off leaves. MLS-S4 measured 5e-16 at
# t = 0.03 (bound 1e-12); RBF-GE 4.7e-7 (its local systems, condition ~1e9 near the flat
# limit, amplify the round-off; bound 1e-5). A lattice 1e-6 longer along y than along x
# breaks it by 1e-6 (MLS-S4) and 2.8e-5 (RBF-GE); an anisotropy axis off by 1e-4 rad by
# 4.6e-6 (MLS-S4: caught; RBF-GE's bound is above it).
MIRROR_TOLERANCE = {"mls_s4": 1e-12, "rbf_ge": 1e-5}


@pytest.mark.parametrize("family", ["mls_s4", "rbf_ge"])
def test_a_seed_touching_a_wall_grows_mirror_symmetric(family, tmp_path):
    ds = seed_run(tmp_path, f"kernel={family}", "scene.centre=[0.05,0.6]")
    assert_sane(ds)
    up, down = ds.tip_distance_arm.values[-1, [1, 3]]  # theta0 = 0: arms at 90 and 270 deg
    assert up == pytest.approx(down, rel=MIRROR_TOLERANCE[family])
    assert float(ds.wall_gap[-1]) < SPACING  # the solid stays attached to the wall


@pytest.mark.parametrize("family", ["mls_s4", "rbf_ge"])
def test_two_seeds_merge_into_one_solid(family, tmp_path):
    ds = seed_run(tmp_path, f"kernel={family}", "scene.centres=[[0.42,0.6],[0.78,0.6]]",
                  "t_end=0.04", scene="multi_seed")
    assert_sane(ds)
    assert solid_components(ds, 0) == 2 and solid_components(ds, -1) == 1


def test_dt_just_under_the_bound_runs_and_just_over_is_refused(tmp_path):
    bound = float(seed_run(tmp_path / "auto", "t_end=0.002").attrs["dt_bound"])
    assert_sane(seed_run(tmp_path / "under", f"dt={0.9 * bound!r}"))
    with pytest.raises(ConfigError, match=rf"above the stability bound dt < {bound:.4g}"):
        seed_run(tmp_path / "over", f"dt={1.1 * bound!r}")


@pytest.mark.parametrize("family", ["mls_s4", "rbf_ge"])
def test_deeper_undercooling_grows_faster_and_stays_bounded(family, tmp_path):
    usual = seed_run(tmp_path / "u1", f"kernel={family}")
    deeper = seed_run(tmp_path / "u15", f"kernel={family}", "model.undercooling=1.5")
    assert_sane(deeper)
    assert float(deeper.solid_fraction[-1]) > 1.2 * float(usual.solid_fraction[-1])
