"""Figures of scene ``heat``, drawn from its result file alone: the particles with their
ghosts and normals (``+plot=particles``, paper Figs. 5-6) and the last temperature field."""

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
    x, y = ds.x.values[domain], ds.y.values[domain]
    T = ds.T.values[-1, domain]
    figure = Figure(figsize=(6, 5), dpi=120)
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    dot = max(2.0, 20000.0 / max(len(x), 1))
    image = axes.scatter(x, y, c=T, s=dot, cmap="inferno", linewidths=0)
    figure.colorbar(image, ax=axes, label="T")
    axes.set_aspect("equal")
    axes.set_title(f"T at t = {float(ds.t_snapshot[-1]):.4g} ({ds.attrs['geometry']}, "
                   f"{ds.attrs['initial']})")
    save_figure(figure, path, bbox_inches="tight")
    return path
