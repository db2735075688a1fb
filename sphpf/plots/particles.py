"""Figures of a particle discretization (paper Figs. 5-6). Imported by scenes and reports,
never by numerics.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sphpf.boundary.ghosts import ghost_pairs
from sphpf.io import save_figure
from sphpf.particles import DOMAIN, ParticleSet


def plot_particles(
    particles: ParticleSet, normals: np.ndarray, path: str | Path, title: str | None = None
) -> Path:
    """Save a PNG of the domain particles, the ghosts and their normals (paper Figs. 5-6).

    Parameters
    ----------
    particles : ParticleSet
        With ghosts appended (:func:`sphpf.boundary.ghosts.append_ghosts`).
    normals : (g, d) array
        The ghosts' normals, in the ghosts' order (``Ghosts.normal``).
    path : str or Path
        Where to write the PNG.
    title : str or None
        Figure title; None says how many ghosts and the spacing.

    Returns
    -------
    Path
    """
    # The object-oriented API with the Agg canvas: no global backend switch.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    def planar(x: np.ndarray) -> np.ndarray:
        return x if x.shape[1] == 2 else np.column_stack([x[:, 0], np.zeros(len(x))])

    ghost_index, parent_index = ghost_pairs(particles)
    if len(normals) != len(ghost_index):
        raise ValueError(f"normals: {len(normals)} rows for {len(ghost_index)} ghosts")
    x = planar(particles.x)
    normals = planar(np.asarray(normals, dtype=np.float64))
    interior = (particles.kind == DOMAIN) & ~particles.is_boundary
    figure = Figure(figsize=(7, 7), dpi=150)
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    dot = max(0.5, 2000.0 / max(len(x), 1))
    axes.scatter(*x[interior].T, s=dot, c="0.6", linewidths=0, label="domain particles")
    axes.scatter(
        *x[particles.is_boundary].T, s=2 * dot, c="k", linewidths=0, label="boundary particles"
    )
    axes.scatter(*x[ghost_index].T, s=3 * dot, c="tab:red", linewidths=0, label="ghost particles")
    axes.quiver(
        *x[parent_index].T, *normals.T, color="tab:blue", angles="xy", scale_units="xy",
        scale=1.0 / particles.spacing, width=0.002, label="outward normals",
    )  # fmt: skip
    axes.set_aspect("equal")
    # Below the axes, where it hides no particle.
    axes.legend(loc="upper center", bbox_to_anchor=(0.5, -0.06), ncol=4, fontsize=8, markerscale=3)
    axes.set_title(title or f"{len(ghost_index)} ghosts, spacing {particles.spacing:g}")
    path = Path(path)
    save_figure(figure, path, bbox_inches="tight")
    return path
