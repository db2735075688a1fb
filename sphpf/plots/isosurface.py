"""A 3D interface as a shaded isosurface, headless: marching cubes (scikit-image's
``measure.marching_cubes``) on a field sampled on a regular grid, drawn as matplotlib
triangles lit from one direction, so a person sees a 3D crystal without ParaView.

:func:`isosurface` returns the triangulated surface (vertices in the grid's coordinates,
faces); :func:`surface_area` measures it; :func:`draw_isosurface` puts it on a 3D axes;
:func:`mirrored` unfolds a field of the octant (three symmetry planes through the origin)
into the whole crystal.
"""

from __future__ import annotations

import numpy as np

#: the light's direction (towards the viewer's upper left) and the ambient share of shading
LIGHT = np.array([-1.0, -1.0, 2.0]) / np.sqrt(6.0)
AMBIENT = 0.35


def isosurface(field: np.ndarray, level: float, spacing: float,
               origin=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """The ``level`` surface of ``field`` (``[ix, iy, iz]`` on a grid of ``spacing`` whose
    first sample sits at ``origin``): vertices ``(n, 3)`` in space and faces ``(m, 3)``
    (vertex ids). Refused in one line when the level is not crossed."""
    from skimage.measure import marching_cubes

    if not field.min() < level < field.max():
        raise ValueError(f"level {level:g} is not crossed: the field lies in "
                         f"[{field.min():.4g}, {field.max():.4g}]")
    vertices, faces, _, _ = marching_cubes(field, level=level, spacing=(spacing,) * 3)
    return vertices + np.asarray(origin, float), faces


def surface_area(vertices: np.ndarray, faces: np.ndarray) -> float:
    """The sum of the triangles' areas."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    return float(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())


def mirrored(field: np.ndarray, on_planes: bool = False) -> np.ndarray:
    """A field on the octant's cells (``[ix, iy, iz]``, cell 0 next to each symmetry plane)
    unfolded across the three planes: the whole crystal, twice the cells a side.
    ``on_planes``: the points of index 0 lie on the planes (lattice particles), kept once."""
    for axis in range(3):
        outer = np.take(field, range(1, field.shape[axis]), axis=axis) if on_planes else field
        field = np.concatenate([np.flip(outer, axis=axis), field], axis=axis)
    return field


def draw_isosurface(axes, vertices: np.ndarray, faces: np.ndarray,
                    color=(0.45, 0.62, 0.85)) -> None:
    """The surface on a matplotlib 3D ``axes``, each triangle shaded by its normal against
    :data:`LIGHT` (Lambert, plus :data:`AMBIENT`), on equal axes."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    triangles = vertices[faces]
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    # marching cubes orients faces consistently, but which side is "out" depends on the
    # field's sign: light both sides alike
    light = AMBIENT + (1.0 - AMBIENT) * np.abs(normals @ LIGHT)
    shades = np.clip(light[:, None] * np.asarray(color)[None, :], 0.0, 1.0)
    axes.add_collection3d(Poly3DCollection(triangles, facecolors=shades, edgecolor="none"))
    lower, upper = vertices.min(axis=0), vertices.max(axis=0)
    centre, half = (lower + upper) / 2.0, (upper - lower).max() / 2.0
    for name, c in zip("xyz", centre, strict=True):
        getattr(axes, f"set_{name}lim")(c - half, c + half)
    axes.set_box_aspect((1.0, 1.0, 1.0))
    axes.set(xlabel="x", ylabel="y", zlabel="z")
