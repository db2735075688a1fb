"""``+plot=band``: the narrow band's nodes coloured by psi at the snapshot times (paper
Fig. 24), drawn from the result file alone (its ragged ``band_*`` snapshots)."""

from __future__ import annotations

import math
from pathlib import Path

from sphpf.io import load


def plot(config, path) -> list:
    """``band.png`` beside the result file, one panel per band snapshot."""
    if not (config.plot.band and config.output.plot):
        return []
    # matplotlib only when a figure is drawn (its import is 0.3-0.9 s of a run)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    ds = load(path)
    if "band_count" not in ds:
        return []
    count = ds.sizes["band_snapshot"]
    cols = min(count, 3)
    rows = math.ceil(count / cols)
    figure = Figure(figsize=(4.2 * cols, 4.0 * rows), dpi=120)
    FigureCanvasAgg(figure)
    extent = (float(ds.x.min()), float(ds.x.max()), float(ds.y.min()), float(ds.y.max()))
    size = 0.6 * float(ds.attrs.get("band_spacing", 0.02)) / 0.02
    for k in range(count):
        start, n = int(ds.band_start[k]), int(ds.band_count[k])
        part = slice(start, start + n)
        axes = figure.add_subplot(rows, cols, k + 1)
        image = axes.scatter(ds.band_x.values[part], ds.band_y.values[part],
                             c=ds.band_psi.values[part], s=size, cmap="coolwarm", vmin=0.0,
                             vmax=1.0, linewidths=0)
        axes.set_xlim(extent[0], extent[1])
        axes.set_ylim(extent[2], extent[3])
        axes.set_aspect("equal")
        axes.set_title(f"t = {float(ds.band_t[k]):.3g}: {n} band nodes", fontsize=9)
    figure.colorbar(image, ax=figure.axes, label="psi", shrink=0.8)
    out = Path(path).with_name("band.png")
    figure.savefig(out)
    return [out]
