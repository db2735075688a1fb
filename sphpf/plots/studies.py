"""Figures of the study reports (sphpf.report), drawn from result files alone: 0.5-isocontours of
compared runs in one axes, psi / T fields on the domain as it is (holes and cavities blank,
walls drawn), time series (solid fraction, tip distance), curves of a table's columns."""

from __future__ import annotations

import numpy as np
import pandas as pd
import xarray as xr
from matplotlib import colormaps
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter
from matplotlib.tri import Triangulation

from sphpf.geometry.curves import triangles_inside
from sphpf.io import load, wall_loops

STYLES = ("-", "--", "-.", ":")
#: line style of a method family in :func:`curves` (the rest solid)
FAMILY_STYLES = {"SPH": "--", "FD 5": ":", "FD 9": ":"}


def subplots(rows: int = 1, columns: int = 1, size=(6.0, 5.0), **kwargs):
    """A figure (no pyplot: nothing global) and its axes."""
    figure = Figure(figsize=(size[0] * columns, size[1] * rows), dpi=110)
    return figure, figure.subplots(rows, columns, squeeze=False, **kwargs)


def draw_walls(ax, ds: xr.Dataset) -> None:
    for loop in wall_loops(ds):
        closed = np.vstack([loop, loop[:1]])
        ax.plot(closed[:, 0], closed[:, 1], color="0.3", lw=0.8)


def contour_overlay(ax, paths, labels, title: str = "", rotate=None) -> None:
    """The final psi = 0.5 isocontours of ``paths`` in one axes, with the first run's walls.
    ``rotate``: per run, degrees to turn its contour by about its (first) seed, e.g. minus
    each run's theta0 to lay all orientations on one another (walls are then not drawn)."""
    for k, (path, label) in enumerate(zip(paths, labels, strict=True)):
        ds = load(path)
        x, y = ds.contour_x.values, ds.contour_y.values
        if rotate is not None:
            angle, cx, cy = np.radians(rotate[k]), float(ds.seed_x[0]), float(ds.seed_y[0])
            x, y = (cx + np.cos(angle) * (x - cx) - np.sin(angle) * (y - cy),
                    cy + np.sin(angle) * (x - cx) + np.cos(angle) * (y - cy))
        elif k == 0:
            draw_walls(ax, ds)
        ax.plot(x, y, STYLES[k // 10 % 4],
                color=f"C{k % 10}", lw=1.0, label=label)
    ax.set_aspect("equal")
    ax.set_title(title or "psi = 0.5 at the end of each run")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))


def fields(paths, labels, zoom: float | None = None) -> Figure:
    """psi and T of the last snapshot of each run (one row per run), on the domain's own
    triangles. ``zoom``: show only this half-width around the domain's centre."""
    figure, axes = subplots(len(paths), 2, size=(4.6, 4.0))
    for row, (path, label) in enumerate(zip(paths, labels, strict=True)):
        ds = load(path)
        x, y = ds.x.values, ds.y.values
        triangulation = Triangulation(x, y, triangles_inside(np.column_stack([x, y]),
                                                             wall_loops(ds)))
        for col, (name, cmap) in enumerate((("psi", "viridis"), ("T", "inferno"))):
            ax = axes[row, col]
            values = ds[name].values[-1]
            top = max(values.max(), 1.0) if name == "psi" else values.max() + 1e-9
            image = ax.tricontourf(triangulation, values, cmap=cmap,
                                   levels=np.linspace(min(values.min(), 0.0), top, 31))
            draw_walls(ax, ds)
            figure.colorbar(image, ax=ax, shrink=0.8)
            ax.set_aspect("equal")
            ax.set_title(f"{name}, {label}, t = {float(ds.t_snapshot[-1]):.3g}", fontsize=8)
            if zoom:
                cx, cy = 0.5 * (x.min() + x.max()), 0.5 * (y.min() + y.max())
                ax.set_xlim(cx - zoom, cx + zoom)
                ax.set_ylim(cy - zoom, cy + zoom)
    figure.tight_layout()
    return figure


def series(ax, paths, labels, name: str = "solid_fraction") -> None:
    """``name(time)`` of each run against t."""
    for k, (path, label) in enumerate(zip(paths, labels, strict=True)):
        ds = load(path)
        ax.plot(ds.t.values, ds[name].values, STYLES[k // 10 % 4], color=f"C{k % 10}",
                label=label)
    ax.set_xlabel("t")
    ax.set_ylabel(ds[name].attrs.get("long_name", name) if paths else name)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)


def curves(ax, table: pd.DataFrame, x: str, y: str, by: str = "method", log: bool = True,
           front: np.ndarray | None = None) -> None:
    """``y`` against ``x``, one curve per value of ``by`` (sorted by ``x``); ``front``: a mask
    of rows to mark (e.g. the Pareto front), joined by a black line."""
    groups = list(table.groupby(by, sort=False))
    # more curves than the default cycle's 10 colours: tab20, so that no two share a colour
    palette = colormaps["tab20"].colors if len(groups) > 10 else [f"C{k}" for k in range(10)]
    for k, (name, group) in enumerate(groups):
        group = group.sort_values(x)
        family = str(name).split("-")[0]
        # the narrow bands apart from the full-domain runs of their family (speed_vs_error)
        marker = "s" if family.startswith("FD") else "D" if "Gauss band" in str(name) \
            else "^" if "band" in str(name) else "o"
        ax.plot(group[x], group[y].abs() if log else group[y], FAMILY_STYLES.get(family, "-"),
                marker=marker, color=palette[k % len(palette)], label=str(name), ms=4)
    if front is not None and front.any():
        best = table[front].sort_values(x)
        ax.plot(best[x], best[y].abs(), "k-", lw=2.5, alpha=0.35, label="Pareto front")
    if log:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())  # labels on every minor tick overlap
    ax.set_xlabel(x)
    ax.set_ylabel(f"|{y}|" if log else y)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
