"""Scene peaks (section 4.1): the exact derivatives, convergence orders and the paper's
orderings between families."""

import numpy as np
import pytest

from sphpf.config import Config, KernelConfig, ParticlesConfig
from sphpf.exact import peaks, peaks_gradient
from sphpf.scenes.peaks import PeaksScene, run


def test_peaks_gradient_against_finite_differences():
    rng = np.random.default_rng(3)
    x, y = rng.uniform(-3, 3, (2, 500))
    step = 1e-6
    dfdx, dfdy = peaks_gradient(x, y)
    np.testing.assert_allclose(dfdx, (peaks(x + step, y) - peaks(x - step, y)) / (2 * step),
                               atol=1e-6)
    np.testing.assert_allclose(dfdy, (peaks(x, y + step) - peaks(x, y - step)) / (2 * step),
                               atol=1e-6)


def peaks_run(family, n, gamma=0.01, degree=None):
    defaults = {"sph": 0, "rbf": 1, "mls": 2}
    kernel = KernelConfig(family=family, gamma=gamma,
                          degree=defaults[family[:3]] if degree is None else degree,
                          h=3.0 if family == "sph_gauss" else 2.5)
    ds = run(Config(scene=PeaksScene(), kernel=kernel, particles=ParticlesConfig(n=n)))
    return float(ds.rel_error_dfdx), float(ds.rel_error_dfdy)


@pytest.mark.parametrize("family", ["mls_s3", "mls_s4", "rbf_imq"])
def test_peaks_derivative_error_converges_at_second_order(family):
    ns = (41, 81, 161)
    errors = [peaks_run(family, n, gamma=1.0)[0] for n in ns]
    spacing = [6.0 / (n - 1) for n in ns]
    order = np.polyfit(np.log(spacing), np.log(errors), 1)[0]
    assert order == pytest.approx(2.0, abs=0.25)


def test_paper_orderings_at_n81():
    err = {name: peaks_run(name, 81)[0] for name in
           ("sph_wendland", "sph_cubic", "mls_s3", "mls_s4", "rbf_ge")}
    # normalized SPH clearly worse than RBF and MLS (Figs. 10-11)
    assert min(err["sph_wendland"], err["sph_cubic"]) > 2 * max(err["mls_s3"], err["mls_s4"],
                                                                 err["rbf_ge"])
    # MLS-S3 and MLS-S4 close to each other (within a factor 3)
    assert 1 / 3 < err["mls_s3"] / err["mls_s4"] < 3
    # RBF-GE error drops as gamma goes 1 -> 0.01; RBF-IMQ's as gamma goes 0.01 -> 10
    ge = [peaks_run("rbf_ge", 81, gamma)[0] for gamma in (1.0, 0.1, 0.01)]
    assert ge[0] > ge[1] > ge[2] and ge[0] / ge[2] > 5
    imq = [peaks_run("rbf_imq", 81, gamma)[0] for gamma in (0.01, 1.0, 10.0)]
    assert imq[0] > imq[1] > imq[2] and imq[0] / imq[2] > 5


def test_rbf_ge_gamma_0001_is_built_and_as_accurate_as_measured():
    """Near the flat limit the default kernel.max_condition (1e30) builds the weights; the
    round-off of the local solves then costs accuracy: measured rel. errors 4.1e-4 (d/dx)
    and 2.5e-3 (d/dy) at n = 81, against 2.1e-4 and 7.1e-4 at gamma = 0.01. Each within
    twice its measured value: a refusal, or a loss of accuracy of 2x, fails."""
    error = peaks_run("rbf_ge", 81, gamma=0.001)  # no NumericalError
    assert np.all(np.isfinite(error))
    assert error[0] < 2 * 4.12e-4 and error[1] < 2 * 2.49e-3
