"""The discretization cache: a hit gives exactly what a miss gives, the key follows the keys
a discretization depends on (geometry, particles, kernel, boundary) and nothing else, and a
damaged entry is rebuilt."""

import numpy as np
import pytest
from conftest import composed

from sphpf.discretization import cache
from sphpf.discretization.build import discretize
from sphpf.io import load
from sphpf.runner import run

SMALL = ["geometry.length=1.2", "particles.spacing=0.06", "t_end=0.01", "output.every=20",
         "output.plot=false"]


def cached(tmp_path, *overrides):
    return composed(*SMALL, "cache.enabled=true", f"cache.dir={tmp_path / 'cache'}",
                    *overrides)


def test_a_hit_gives_the_same_run_bit_for_bit(tmp_path):
    miss = load(run(cached(tmp_path), tmp_path / "a"))
    hit = load(run(cached(tmp_path), tmp_path / "b"))
    assert miss.attrs["discretization_cache"] == "miss"
    assert hit.attrs["discretization_cache"] == "hit"
    assert hit.attrs["discretization_key"] == miss.attrs["discretization_key"]
    for name in ("solid_fraction", "tip_distance", "psi", "T", "x", "y", "volume"):
        np.testing.assert_array_equal(hit[name].values, miss[name].values)
    assert hit.attrs["dt_bound"] == miss.attrs["dt_bound"]


def test_a_model_key_hits_and_a_kernel_key_misses(tmp_path):
    first = discretize(cached(tmp_path))
    assert first.cache_status == "miss"
    model = discretize(cached(tmp_path, "model.theta0=45", "model.latent_heat=2.0", "dt=1e-5",
                              "scene.radius=0.2"))
    assert (model.cache_status, model.cache_key) == ("hit", first.cache_key)
    np.testing.assert_array_equal(model.ops.laplacian, first.ops.laplacian)
    kernel = discretize(cached(tmp_path, "kernel.h=3"))
    assert kernel.cache_status == "miss" and kernel.cache_key != first.cache_key
    spacing = discretize(cached(tmp_path, "particles.spacing=0.05"))
    assert spacing.cache_key not in (first.cache_key, kernel.cache_key)


def test_the_spectrum_is_kept_with_the_discretization(tmp_path, monkeypatch):
    """The second discretization reads the spectrum back: the check is computed once (a
    recompute would give an equal report, so the count is what tells them apart)."""
    from sphpf.discretization import build

    computed = []

    def counting(*args, **kwargs):
        computed.append(1)
        return forward_euler_report(*args, **kwargs)

    forward_euler_report = build.forward_euler_report
    monkeypatch.setattr(build, "forward_euler_report", counting)
    first = discretize(cached(tmp_path))
    report = first.spectrum()
    assert len(computed) == 1
    assert cache.spectrum_path(first.cache_path).is_file()
    again = discretize(cached(tmp_path)).spectrum()
    assert again == report
    assert len(computed) == 1, "the stored spectrum was computed again instead of read back"


def test_a_cached_spectrum_serves_a_run_as_long_or_shorter(tmp_path):
    """The stored spectrum's growth screen is sized by the run that computed it
    (``horizon``): a longer run checks again and stores its finer screen; a shorter run takes
    the finer one as it is."""
    arpack = ("geometry.length=2.4", "particles.spacing=0.03")  # 6,561 particles: ARPACK
    short = discretize(cached(tmp_path, *arpack)).spectrum(horizon=0.05)
    long = discretize(cached(tmp_path, *arpack)).spectrum(horizon=0.5)
    assert short.method == long.method == "arpack"
    assert long.resolution < short.resolution  # rho ~ 2e4: 1e-3 and 1e-4 of it
    assert cache.load_spectrum(discretize(cached(tmp_path, *arpack)).cache_path) == long
    again = discretize(cached(tmp_path, *arpack)).spectrum(horizon=0.05)
    assert again == long


@pytest.mark.parametrize("damage", ["truncate", "other_key"])
def test_a_damaged_entry_is_rebuilt(tmp_path, damage):
    first = discretize(cached(tmp_path))
    path = first.cache_path
    if damage == "truncate":
        path.write_bytes(path.read_bytes()[:1000])
    else:
        arrays = dict(np.load(path))  # an entry whose stored key is another's
        arrays["key"] = np.array("0" * 24)
        np.savez(path, **arrays)
    again = discretize(cached(tmp_path))
    assert again.cache_status == "miss"
    np.testing.assert_array_equal(again.ops.laplacian, first.ops.laplacian)
    assert discretize(cached(tmp_path)).cache_status == "hit"  # the rebuilt entry


def test_cache_off_builds_and_stores_nothing(tmp_path):
    disc = discretize(cached(tmp_path, "cache.enabled=false"))
    assert disc.cache_status == "off" and disc.cache_path is None
    assert not (tmp_path / "cache").exists()
