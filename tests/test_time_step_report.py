"""Report time_step: from three reduced runs of the experiment (dt halved twice), the
observed order is forward Euler's (first), and the sentence's dt -> 0 limits and errors are
those of Richardson's formula applied to the result files."""

import math

import numpy as np
from conftest import composed, report_module

from sphpf.io import load
from sphpf.runner import run

T = 0.05


def test_time_step_report_extrapolates_at_forward_eulers_order(tmp_path):
    tips, solids = [], []
    for safety in (0.9, 0.45, 0.225):  # the experiment's sweep, on the disk at 0.05
        config = composed("particles.spacing=0.05", f"t_end={T}", f"scene.dt_safety={safety}",
                          f"cache.dir={tmp_path / 'cache'}", "output.plot=false",
                          "narrow_band=off", base=())
        with load(run(config, tmp_path / "sweep" / str(safety))) as ds:
            tips.append(float(np.interp(T, ds.t.values, ds.tip_distance.values)))
            solids.append(float(np.interp(T, ds.t.values, ds.solid_fraction.values)))
    report_module("time_step").main([str(tmp_path / "sweep")], T)
    text = (tmp_path / "sweep" / "report.md").read_text().replace(f"tip({T:g}) ->", "tip ->")
    assert (tmp_path / "sweep" / "time_step.png").exists()
    limits = {}
    for name, values in (("tip", tips), ("solid fraction", solids)):
        order = math.log2((values[1] - values[0]) / (values[2] - values[1]))
        assert 0.6 < order < 1.4  # forward Euler: first order in dt
        limits[name] = values[2] + (values[2] - values[1]) / (2.0**order - 1.0)
        assert abs(limits[name] - values[2]) < abs(values[2] - values[0])  # converging
        assert f"{name} -> {limits[name]:.6g} (" in text
        assert f"order {order:.2f})" in text
    assert f"is {100 * (tips[0] / limits['tip'] - 1):+.2f} % in tip and " \
        f"{100 * (solids[0] / limits['solid fraction'] - 1):+.2f} % in solid fraction" in text
