"""Figure of the dendrite scenes, drawn from the result file alone: ``psi_T_final.png``, the
last psi and T with the 0.5 contour."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sphpf.io import load, save_figure


def plot(config, path) -> list:
    """``psi_T_final.png`` beside the result file: the last psi and T with the 0.5 contour,
    drawn from the file alone."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if not config.output.plot:
        return []
    ds = load(path)
    x, y = ds.x.values, ds.y.values
    figure = Figure(figsize=(11, 4.8), dpi=120)
    FigureCanvasAgg(figure)
    for k, (name, cmap) in enumerate((("psi", "viridis"), ("T", "inferno"))):
        axes = figure.add_subplot(1, 2, k + 1)
        values = ds[name].values[-1]
        # levels that cover the data: psi's round-off below 0 must not leave blank bands
        levels = np.linspace(min(values.min(), 0.0), max(values.max(), 1.0 if name == "psi"
                                                          else values.min() + 1e-9), 41)
        image = axes.tricontourf(x, y, values, levels=levels, cmap=cmap)
        axes.plot(ds.contour_x.values, ds.contour_y.values, color="white", lw=0.6)
        figure.colorbar(image, ax=axes, label=name)
        axes.set_aspect("equal")
        axes.set_title(f"{name} at t = {float(ds.t_snapshot[-1]):.4g} ({ds.attrs['solver']}, "
                       f"{ds.attrs['kernel']})")
    figure.tight_layout()
    out = Path(path).with_name("psi_T_final.png")
    save_figure(figure, out)
    return [out]
