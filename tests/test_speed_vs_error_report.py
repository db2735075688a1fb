"""Report speed_vs_error on runs of two integrators: the curves carry the integrator, and the
best integrator of a method is the one whose wall time to the method's finest Euler error is
the smaller, measured where a run reaches it and extrapolated (error ~ h^p from its finest
runs, cost ~ h^-4) where none does, by formulas written out here."""

import math

import pandas as pd
import pytest
from conftest import report_module

svr = report_module("speed_vs_error")


def runs(method, integrator, spacings, errors, walls):
    return pd.DataFrame({"method": method, "solver.integrator": integrator,
                         "particles.spacing": spacings, "resolution": spacings,
                         "error": errors, "wall_s": walls,
                         "tip 0.2": [2.1062 * (1.0 + e) for e in errors],
                         "status": "completed"})


def test_a_faster_integrator_at_equal_error_is_named_best():
    # Euler's finest error is 2 %; ssprk2 reaches 1.5 % at its coarser run, in 5 s
    table = pd.concat([runs("MLS-S4", "euler", [0.04, 0.02], [-0.04, -0.02], [2.0, 30.0]),
                       runs("MLS-S4", "ssprk2", [0.04, 0.02], [-0.015, -0.005], [5.0, 60.0])])
    table = svr.label_runs(table)
    assert sorted(set(table["method"])) == ["MLS-S4", "MLS-S4, ssprk2"]
    (sentence,) = svr.best_integrators(table)
    assert "euler needs 30 s at spacing 0.02 (measured)" in sentence
    assert "ssprk2 needs 5 s at spacing 0.04 (measured)" in sentence
    assert ": best ssprk2." in sentence


def test_an_integrator_that_does_not_reach_the_error_is_extrapolated():
    # ssprk2 stays above 2 %: error ~ h^p from its two runs, wall ~ h^-4 from the finer
    table = svr.label_runs(pd.concat([
        runs("FD 9-point", "euler", [0.04, 0.02], [-0.04, -0.02], [1.0, 16.0]),
        runs("FD 9-point", "ssprk2", [0.04, 0.02], [-0.09, -0.03], [2.0, 32.0])]))
    (sentence,) = svr.best_integrators(table)
    order = math.log(0.09 / 0.03) / math.log(2.0)
    spacing = 0.02 * (0.02 / 0.03) ** (1.0 / order)
    wall = 32.0 * (0.02 / spacing) ** 4
    assert f"ssprk2 needs {wall:.3g} s at spacing {spacing:.3g} (extrapolated: order " \
        f"{order:.2f} in h" in sentence
    assert wall == pytest.approx(32.0 * 1.5 ** (4 / order))
    assert ": best euler." in sentence


def test_eulers_time_error_is_read_at_the_finest_spacing_both_ran():
    table = pd.concat([runs("RBF-GE", "euler", [0.04, 0.02, 0.01], [-0.1, -0.05, -0.03],
                            [1.0, 8.0, 64.0]),
                       runs("RBF-GE", "ssprk2", [0.04, 0.02], [-0.08, -0.02], [2.0, 16.0])])
    (sentence,) = svr.best_integrators(svr.label_runs(table))
    assert f"time error at spacing 0.02 (against ssprk2): {100 * (0.95 / 0.98 - 1):+.2f} %" \
        in sentence and "the other's own error there: -2.00 %." in sentence


def test_one_integrator_names_no_best():
    table = svr.label_runs(runs("MLS-S4", "euler", [0.04, 0.02], [-0.04, -0.02],
                                       [2.0, 30.0]))
    assert svr.best_integrators(table) == [] and set(table["method"]) == {"MLS-S4"}


def test_a_band_run_is_set_beside_the_full_run_nearest_in_wall_time():
    full = runs("MLS-S4", "euler", [0.04, 0.025], [-0.05, -0.01], [10.0, 40.0])
    band = runs("MLS-S4", "euler", [0.02, 0.01], [-0.011, 0.0003], [15.0, 80.0])
    full["band"], band["band"] = False, True
    table = svr.label_runs(pd.concat([full, band], ignore_index=True))
    assert set(table["method"]) == {"MLS-S4", "MLS-S4, band"}
    (sentence,) = svr.band_against_full(table)
    assert sentence == ("MLS-S4, band: at 0.02 |error| 1.10 % in 15 s (the full domain at "
                        "0.04: 5.00 % in 10 s); at 0.01 |error| 0.03 % in 80 s (the full "
                        "domain at 0.025: 1.00 % in 40 s).")


def test_the_cheapest_run_within_each_error_level_is_named_with_fds_factor():
    table = svr.label_runs(pd.concat([
        runs("MLS-S4", "euler", [0.04, 0.02], [-0.008, -0.002], [10.0, 40.0]),
        runs("FD 9-point", "euler", [0.04, 0.02], [-0.04, -0.01], [1.0, 16.0])]))
    one, half, quarter = svr.cheapest_at_levels(table, (0.01, 0.005, 0.001))
    # within 1 %: FD's own 0.02 run (16 s) is more expensive than MLS-S4's 0.04 run (10 s)
    assert one == ("Within 1.00 % the cheapest run is MLS-S4 at 0.04 (10 s, error -0.80 %); "
                   "FD 9-point needs spacing 0.02 and 16 s (measured: 1.6x).")
    order = 2.0  # FD's errors 4 % -> 1 % at halved spacing
    spacing = 0.02 * 0.5 ** (1.0 / order)
    assert half.startswith("Within 0.50 % the cheapest run is MLS-S4 at 0.02 (40 s")
    assert f"needs spacing {spacing:.3g} and {16.0 * (0.02 / spacing) ** 4:.3g} s " \
        f"(extrapolated: order {order:.2f} in h" in half
    assert quarter == "No run is within 0.10 %."


def band_runs(spacings, errors, walls, domain, stencil="isotropic", kernel=None,
              band_name="band"):
    """Lattice band runs of MLS-S4 at band ``spacings`` over domain particles at
    ``domain`` times them (``narrow_band.kernel`` None: the method's family on the band)."""
    table = runs("MLS-S4", "euler", spacings, errors, walls)
    table["particles.spacing"] = [domain * s for s in spacings]
    table["domain ratio"] = table["particles.spacing"] / table["resolution"]
    table["band"], table["band name"] = True, band_name
    table["narrow_band.stencil"], table["narrow_band.kernel"] = stencil, kernel
    table["kernel.family"] = "mls_s4"
    return table


def test_a_band_is_named_by_its_stencil_its_family_and_its_domain_ratio():
    full = runs("MLS-S4", "euler", [0.04], [-0.05], [10.0])
    full["band"], full["kernel.family"] = False, "mls_s4"
    table = svr.label_runs(pd.concat([
        full, band_runs([0.02], [-0.01], [15.0], 2.0),
        band_runs([0.02], [-0.012], [12.0], 3.0, stencil="plain"),
        band_runs([0.02], [-0.02], [20.0], 2.0, kernel="rbf_ge"),
        band_runs([0.0151], [0.002], [45.0], 0.04 / 0.0151, stencil="plain",
                  band_name="Gauss band")], ignore_index=True))
    assert list(table["method"]) == [
        "MLS-S4", "MLS-S4, isotropic band, domain 2x", "MLS-S4, plain band, domain 3x",
        "MLS-S4, isotropic RBF-GE band, domain 2x", "MLS-S4, Gauss band"]
    assert set(table["domain method"]) == {"MLS-S4"}
    # each band's runs are set beside the full-domain runs of the method alone
    sentences = svr.band_against_full(table)
    assert sentences[0] == ("MLS-S4, isotropic band, domain 2x: at 0.02 |error| 1.00 % in "
                            "15 s (the full domain at 0.04: 5.00 % in 10 s).")


def test_a_configuration_run_twice_keeps_its_fastest_run():
    table = runs("FD 9-point", "euler", [0.04, 0.03, 0.04], [-0.2, -0.1, -0.2],
                 [30.0, 9.0, 3.0])
    table["config_hash"] = ["a", "b", "a"]
    kept = svr.fastest_of_repeats(table)
    assert sorted(zip(kept["resolution"], kept["wall_s"], strict=True)) == [(0.03, 9.0),
                                                                       (0.04, 3.0)]


def test_the_cost_is_cpu_seconds_where_every_run_recorded_them():
    # on a shared machine the wall times order the runs the other way round
    table = svr.label_runs(pd.concat([
        runs("MLS-S4", "euler", [0.03], [-0.004], [90.0]),
        runs("RBF-GE", "euler", [0.03], [-0.003], [60.0])], ignore_index=True))
    table["cpu_s"] = [20.0, 50.0]
    assert svr.cost_column(table) == "cpu_s"
    (half,) = svr.cheapest_at_levels(table, (0.005,), cost="cpu_s")
    assert half == "Within 0.50 % the cheapest run is MLS-S4 at 0.03 (20 s, error -0.40 %)."
    (wall,) = svr.cheapest_at_levels(table, (0.005,))
    assert wall.startswith("Within 0.50 % the cheapest run is RBF-GE at 0.03 (60 s")
    table.loc[table.index[0], "cpu_s"] = float("nan")  # a run from before cpu_seconds
    assert svr.cost_column(table) == "wall_s"
