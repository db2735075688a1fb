"""Report time_step: from three reduced runs of the experiment (dt halved twice) for each
of two integrators, the observed orders are theirs (Euler first, ssprk2 second), and the
sentences' dt -> 0 limits and errors are those of Richardson's formula applied to the result
files, the errors against the higher order's limit."""

import math

import numpy as np
from conftest import composed, report_module

from sphpf.io import load
from sphpf.runner import run

T = 0.05


def test_time_step_report_extrapolates_at_each_integrators_order(tmp_path):
    values = {}
    for integrator in ("euler", "ssprk2"):  # the experiment's sweep, on the disk at 0.05
        for safety in (0.9, 0.45, 0.225):
            config = composed("particles.spacing=0.05", f"t_end={T}",
                              f"scene.dt_safety={safety}", f"solver.integrator={integrator}",
                              f"cache.dir={tmp_path / 'cache'}", "output.plot=false",
                              "narrow_band=off", base=())
            with load(run(config, tmp_path / "sweep" / f"{integrator}-{safety}")) as ds:
                values.setdefault(integrator, []).append(
                    [float(np.interp(T, ds.t.values, ds[name].values))
                     for name in ("tip_distance", "solid_fraction")])
    report_module("time_step").main([str(tmp_path / "sweep")], T)
    text = (tmp_path / "sweep" / "report.md").read_text().replace(f"tip({T:g}) ->", "tip ->")
    assert (tmp_path / "sweep" / "time_step.png").exists()
    limits = {}
    for integrator, low, high in (("euler", 0.6, 1.4), ("ssprk2", 1.6, 2.8)):
        for k, name in enumerate(("tip", "solid fraction")):
            runs = [row[k] for row in values[integrator]]
            order = math.log2((runs[1] - runs[0]) / (runs[2] - runs[1]))
            assert low < order < high, (integrator, name, order)  # its own order in dt
            limit = runs[2] + (runs[2] - runs[1]) / (2.0**order - 1.0)
            assert abs(limit - runs[2]) < abs(runs[2] - runs[0])  # converging
            assert f"{name} -> {limit:.6g} (" in text and f"order {order:.2f})" in text
            limits[integrator, name] = limit
    # every error is against the highest order's limit: Euler's largest dt against ssprk2's
    tip, solid = values["euler"][0]
    assert f"is {100 * (tip / limits['ssprk2', 'tip'] - 1):+.2f} % in tip and " \
        f"{100 * (solid / limits['ssprk2', 'solid fraction'] - 1):+.2f} % in solid " \
        "fraction" in text
