"""Helpers for the report scripts in ``reports/``: read a sweep's result files into one table
(a row per run), draw the paper's kinds of figures from the files, write ``report.md``.

Reads files only (xarray, pandas, YAML); never imports the solver. A report script imports
only this package (and :mod:`sphpf.io`), so everything it needs is re-exported here.
"""

from sphpf.diagnostics import axis_tip_curvature_radius, isocontour, tip_parabola
from sphpf.plots.crystal3d import draw_crystal
from sphpf.plots.studies import contour_overlay, curves, fields, series, subplots
from sphpf.report.document import Report, agrees, percent
from sphpf.report.tables import (
    DENDRITE_COLUMNS,
    REFERENCE_TIP,
    at,
    family_label,
    latest,
    method_label,
    observed_order,
    pareto_front,
    read_runs,
    result_files,
    run_dirs,
    scalar_table,
    shown,
    spread,
    swept_keys,
)

__all__ = ["DENDRITE_COLUMNS", "REFERENCE_TIP", "Report", "agrees", "at",
           "axis_tip_curvature_radius", "contour_overlay", "curves", "draw_crystal",
           "family_label", "fields", "isocontour", "latest", "method_label", "observed_order",
           "pareto_front", "percent", "read_runs", "result_files", "run_dirs", "scalar_table",
           "series", "shown", "spread", "subplots", "swept_keys", "tip_parabola"]
