"""Figure of the dendrite scenes, drawn from the result file alone: ``psi_T_final.png``, the
last psi and T with the 0.5 contour, on the domain as it is (holes and cavities blank, walls
drawn)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from sphpf.geometry.curves import triangles_inside
from sphpf.io import load, save_figure, wall_loops


def method(ds: xr.Dataset) -> str:
    """What computed the run, for a title: the kernel on particles, the stencil on a grid."""
    if ds.attrs.get("solver") == "fd":
        return f"FD, {ds.attrs.get('fd_laplacian', '?')}-point"
    if ds.attrs.get("narrow_band") == "on":  # psi's stencil and the particles' kernel differ
        return f"band {ds.attrs['band_kernel']}, particles {ds.attrs['kernel']}"
    return f"{ds.attrs['solver']}, {ds.attrs['kernel']}"


def plot(config, path) -> list:
    """``psi_T_final.png`` beside the result file: the last psi and T with the 0.5 contour,
    drawn from the file alone."""
    if not config.output.plot:
        return []
    # matplotlib only when a figure is drawn (its import is 0.3-0.9 s of a run)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    ds = load(path)
    from matplotlib.tri import Triangulation

    loops = wall_loops(ds)
    x, y = ds.x.values, ds.y.values
    triangulation = Triangulation(x, y, triangles_inside(np.column_stack([x, y]), loops))
    figure = Figure(figsize=(11, 4.8), dpi=120)
    FigureCanvasAgg(figure)
    for k, (name, cmap) in enumerate((("psi", "viridis"), ("T", "inferno"))):
        axes = figure.add_subplot(1, 2, k + 1)
        values = ds[name].values[-1]
        # levels that cover the data: psi's round-off below 0 must not leave blank bands
        levels = np.linspace(min(values.min(), 0.0), max(values.max(), 1.0 if name == "psi"
                                                          else values.min() + 1e-9), 41)
        image = axes.tricontourf(triangulation, values, levels=levels, cmap=cmap)
        axes.plot(ds.contour_x.values, ds.contour_y.values, color="white", lw=0.6)
        for loop in loops:
            closed = np.vstack([loop, loop[:1]])
            axes.plot(closed[:, 0], closed[:, 1], color="0.2", lw=1.0)
        figure.colorbar(image, ax=axes, label=name)
        axes.set_aspect("equal")
        axes.set_title(f"{name} at t = {float(ds.t_snapshot[-1]):.4g} ({method(ds)})")
    # a fixed layout: tight_layout measured every tick label again (0.1-0.17 s a figure)
    figure.subplots_adjust(left=0.04, right=0.98, bottom=0.07, top=0.93, wspace=0.12)
    out = Path(path).with_name("psi_T_final.png")
    save_figure(figure, out)
    return [out]
