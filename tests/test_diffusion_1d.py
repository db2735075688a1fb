"""Scene diffusion_1d (Eqs. 96-98): exact solution, meshfree vs finite differences."""

import numpy as np
import pytest

from sphpf import ConfigError
from sphpf.approx import FAMILIES
from sphpf.config import Config, KernelConfig, ParticlesConfig
from sphpf.exact import bar_diffusion
from sphpf.scenes.diffusion_1d import Diffusion1DScene, run


def test_exact_series_satisfies_the_problem():
    length, diffusivity, t = 50.0, 1.0, 120.0
    x = np.linspace(1.0, 49.0, 25)
    dx, dt = 1e-3, 1e-3
    f_t = (bar_diffusion(x, t + dt, length, diffusivity)
           - bar_diffusion(x, t - dt, length, diffusivity)) / (2 * dt)
    f_xx = (bar_diffusion(x + dx, t, length, diffusivity) - 2 * bar_diffusion(x, t, length, 1.0)
            + bar_diffusion(x - dx, t, length, diffusivity)) / dx**2
    np.testing.assert_allclose(f_t, diffusivity * f_xx, atol=1e-5)
    assert bar_diffusion(np.array([0.0]), t, length, diffusivity)[0] == pytest.approx(1.0)
    flux = (bar_diffusion(np.array([length]), t, length, diffusivity)
            - bar_diffusion(np.array([length - dx]), t, length, diffusivity)) / dx
    assert abs(flux[0]) < 1e-6


def diffusion(family="rbf_ge", scheme="implicit", dt=None, boundary="mirror"):
    spec = FAMILIES[family]
    config = Config(scene=Diffusion1DScene(scheme=scheme, boundary=boundary),
                    kernel=KernelConfig(family=family, degree=spec.default_degree,
                                        h=spec.default_h),
                    particles=ParticlesConfig(), dt=dt)
    return run(config)


@pytest.mark.parametrize("family", ["rbf_ge", "rbf_imq", "mls_s3", "mls_s4", "rbf_phs"])
def test_meshfree_within_1p2_of_finite_differences(family):
    """The paper's case: dx = 0.5, dt = 1, backward Euler (Fig. 12)."""
    ds = diffusion(family).sel(time=[50.0, 200.0, 500.0])
    ratio = ds.max_abs_error / ds.max_abs_error_fd
    assert np.all(ratio.values <= 1.2), ratio.values
    assert np.all(ds.max_abs_error_fd.values < 5e-3)  # the FD reference itself is good


def test_eq90_parent_ghost_is_first_order_at_the_wall():
    """One ghost with the boundary value (Eq. 90 as printed) is worse than the mirror."""
    mirror = diffusion(boundary="mirror").max_abs_error.sel(time=500.0)
    parent = diffusion(boundary="parent").max_abs_error.sel(time=500.0)
    assert parent > 3 * mirror


def test_explicit_refuses_an_unstable_dt_naming_the_bound():
    with pytest.raises(ConfigError, match=r"stability bound dt <= 0\.09"):
        diffusion(scheme="explicit", dt=0.5)


def test_explicit_auto_dt_runs_stably_and_converges_to_exact():
    ds = diffusion(scheme="explicit", dt="auto")
    assert float(ds.dt) < float(ds.dt_bound)
    assert np.all(np.isfinite(ds.f.values))
    assert float(ds.max_abs_error.sel(time=500.0)) < 1e-4
