"""Figure of a 3D crystal (scenes ``kr_steady_tip`` and ``seed`` on a 3D geometry), drawn from
the result file alone: ``crystal_3d.png``, the last phi = 0 surface (Kobayashi's psi = 0.5:
:data:`INTERFACE`) as a shaded isosurface
(:mod:`sphpf.plots.isosurface`), unfolded from the octant into the whole crystal, beside the
tip position and velocity against time. A 3D band's result draws the band's own last phi
(``phi_fine``, on its key grid) rather than the coarse heat particles' copy. A 2D result
draws nothing here."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from sphpf.io import load, save_figure
from sphpf.plots.isosurface import draw_isosurface, isosurface, mirrored

#: each model's interface level, its tip series and the units of length and time (none:
#: Kobayashi's are dimensionless)
INTERFACE = {"karma_rappel": (0.0, "tip_phi0", " [W0]", " [tau0]"),
             "kobayashi": (0.5, "tip_100", "", "")}
#: the fine field is thinned to at most this many samples a side before it is unfolded
#: (the figure's triangles grow as its square; 0.8 W0 nodes in a 288 W0 octant are 361)
FIGURE_SAMPLES = 96


def fine_field(ds: xr.Dataset) -> tuple[np.ndarray, float, np.ndarray]:
    """A 3D band's ``phi_fine`` (``[ix, iy, iz]``, its first node on the octant's planes)
    thinned to :data:`FIGURE_SAMPLES` a side, its spacing and first node."""
    field = ds["phi_fine"].values
    stride = max(1, -(-max(field.shape) // FIGURE_SAMPLES))
    spacing = float(ds["fine_x"].values[1] - ds["fine_x"].values[0])
    return field[::stride, ::stride, ::stride], stride * spacing, np.zeros(3)


def cell_field(ds: xr.Dataset, name: str = "psi") -> tuple[np.ndarray, float, np.ndarray]:
    """The last snapshot of ``name`` on the result's cells as a ``[ix, iy, iz]`` array, the
    cell size and the first cell's centre (the cells are a regular grid: their centres'
    offsets from the lowest, divided by the size, are whole numbers)."""
    points = np.column_stack([ds.x.values, ds.y.values, ds.z.values])
    lower = points.min(axis=0)
    size = float(np.min(np.diff(np.unique(points[:, 0]))))
    index = np.rint((points - lower) / size).astype(int)
    field = np.full(index.max(axis=0) + 1, np.nan)
    field[index[:, 0], index[:, 1], index[:, 2]] = ds[name].values[-1]
    if np.isnan(field).any():
        raise ValueError("the result's cells are not a full regular grid")
    return field, size, lower


def draw_crystal(surface, ds: xr.Dataset, level: float, octant: bool) -> None:
    """The result's last ``level`` surface on the 3D axes ``surface``, unfolded from the
    octant when ``octant``, titled with its time."""
    field, size, lower = fine_field(ds) if "phi_fine" in ds else cell_field(ds)
    # the octant's first cells sit half a cell from its symmetry planes: unfolded, the
    # whole crystal's cells run from -(n - 1/2) to n - 1/2 cells; lattice particles' and
    # band nodes' first nodes sit on the planes: unfolded, from -(n - 1) to n - 1 spacings
    on_planes = octant and bool(np.all(np.abs(lower) < 1e-9 * size))
    whole = mirrored(field, on_planes) if octant else field
    first = np.array(field.shape) - (1.0 if on_planes else 0.5)
    origin = -first * size if octant else lower
    draw_isosurface(surface, *isosurface(whole, level, size, origin))
    surface.set_title(f"{'psi' if level else 'phi'} = {level:g} at t = "
                      f"{float(ds.t_snapshot[-1]):.4g} "
                      f"({'unfolded from the octant' if octant else 'the box'})")


def plot(config, path) -> list:
    """``crystal_3d.png`` beside a 3D result file (module docstring); nothing for 2D."""
    if not config.output.plot:
        return []
    ds = load(path)
    if "z" not in ds.coords:
        return []
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    level, tip, length, time = INTERFACE[config.model.name]
    octant = config.geometry.name == "octant"
    figure = Figure(figsize=(11, 4.8), dpi=120)
    FigureCanvasAgg(figure)
    draw_crystal(figure.add_subplot(1, 2, 1, projection="3d"), ds, level, octant)
    axes = figure.add_subplot(1, 2, 2)
    axes.plot(ds.t.values, ds[tip].values, color="C0",
              label="tip along x" if tip == "tip_phi0" else "tip along the crystal's [100]")
    axes.set(xlabel=f"t{time}", ylabel=f"tip position{length}")
    velocity = axes.twinx()
    velocity.plot(ds.t.values, ds.tip_velocity.values, color="C1", label="tip velocity")
    velocity.set_ylabel("V [W0 / tau0]" if length else "V")
    axes.legend(loc="upper left")
    velocity.legend(loc="lower right")
    figure.subplots_adjust(left=0.02, right=0.92, bottom=0.1, top=0.92, wspace=0.25)
    out = Path(path).with_name("crystal_3d.png")
    save_figure(figure, out)
    return [out]
