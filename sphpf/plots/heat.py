"""Figures of scene ``heat``, drawn from its result file alone: the particles with their
ghosts and normals (``+plot=particles``, paper Figs. 5-6; 2D) and the last temperature
field (in 3D its three mid-plane slices)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from sphpf.io import load, save_figure
from sphpf.particles import DOMAIN, GHOST, ParticleSet
from sphpf.plots.particles import plot_particles as draw_particles


def plot(config, path: str | Path) -> list[Path]:
    """Figures beside the result file ``path``, from the file alone.

    ``+plot=particles``: ``particles.png`` (domain particles, ghosts, normals: paper
    Figs. 5-6); ``output.plot``: ``T_final.png`` (the last recorded field).
    """
    ds = load(path)
    out = []
    if config.plot.particles:
        out.append(plot_particle_set(ds, Path(path).with_name("particles.png")))
    if config.output.plot:
        out.append(plot_field(ds, Path(path).with_name("T_final.png")))
    return out


def _particle_set(ds: xr.Dataset) -> tuple[ParticleSet, np.ndarray]:
    kind = ds.kind.values
    ghost = kind == GHOST
    particles = ParticleSet(
        x=np.column_stack([ds.x.values, ds.y.values]),
        volume=ds.volume.values,
        kind=kind,
        parent=ds.parent.values.astype(np.int64),
        is_boundary=ds.is_boundary.values.astype(bool),
        spacing=float(ds.spacing),
    )
    return particles, np.column_stack([ds.normal_x.values[ghost], ds.normal_y.values[ghost]])


def plot_particle_set(ds: xr.Dataset, path: Path) -> Path:
    particles, normals = _particle_set(ds)
    title = (f"{ds.attrs['geometry']}, {ds.attrs['distribution']} particles: "
             f"{int(ds.n_particles)} domain, {int(ds.n_ghosts)} {ds.attrs['ghosts']} ghosts")
    return draw_particles(particles, normals, path, title=title)


def plot_field(ds: xr.Dataset, path: Path) -> Path:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    domain = ds.kind.values == DOMAIN
    names = ("x", "y", "z") if "z" in ds.coords else ("x", "y")
    x = np.column_stack([ds[name].values[domain] for name in names])
    T = ds.T.values[-1, domain]
    # 2D: the field; 3D: the particles within half a spacing of each mid-plane
    if len(names) == 2:
        slices = [((0, 1), np.ones(len(x), dtype=bool), "")]
    else:
        middle, half = 0.5 * (x.min(axis=0) + x.max(axis=0)), 0.5 * float(ds.spacing)
        slices = [(tuple(a for a in range(3) if a != k), np.abs(x[:, k] - middle[k]) <= half,
                   f"{names[k]} = {middle[k]:.3g}") for k in (2, 1, 0)]
    figure = Figure(figsize=(6 * len(slices) if len(slices) > 1 else 6, 5), dpi=120)
    FigureCanvasAgg(figure)
    for column, ((a, b), rows, label) in enumerate(slices):
        axes = figure.add_subplot(1, len(slices), column + 1)
        dot = max(2.0, 20000.0 / max(int(rows.sum()), 1))
        image = axes.scatter(x[rows, a], x[rows, b], c=T[rows], s=dot, cmap="inferno",
                             linewidths=0, vmin=T.min(), vmax=T.max())
        axes.set_aspect("equal")
        axes.set_xlabel(names[a])
        axes.set_ylabel(names[b])
        axes.set_title(f"T at t = {float(ds.t_snapshot[-1]):.4g} ({ds.attrs['geometry']}, "
                       f"{ds.attrs['initial']}){', ' + label if label else ''}", fontsize=9)
    figure.colorbar(image, ax=figure.axes, label="T")
    save_figure(figure, path, bbox_inches="tight")
    return path
