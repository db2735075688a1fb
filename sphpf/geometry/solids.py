"""3D domain builders, registered by name in :data:`sphpf.geometry.GEOMETRIES`, with their
schemas (``geometry=<name>``, registered in ``sphpf.config.GEOMETRY_SCHEMAS``):

- ``box``: ``[x0, x0 + L]^3``, default the unit cube at the origin.
- ``sphere``: the ball ``|x - c| <= R``, default the unit ball at the origin.
- ``box_with_sphere_hole``: a box with a spherical cavity (default: side 2 centred at the
  origin, cavity of radius 0.25 at its centre).
- ``octant``: the box ``[0, L] x [0, W]^2`` (``width`` W, null: L) whose three faces at
  the origin are symmetry planes (a dendrite grown from the corner fills one octant of the
  full one). For the zero-flux fields of this issue a symmetry plane and a wall are the
  same condition (the even extension), so its ghosts are those of the box; the planes are
  named in ``symmetry``.

A 3D domain is the intersection of the inner sides of its walls (:class:`Wall`: a face
plane or a sphere), each with an exact signed distance (negative inside) and outward
normal, so ghosts take exact normals instead of the 2D distance-grid construction of
:mod:`sphpf.boundary.distance`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from sphpf import ConfigError
from sphpf.geometry.domain import Domain, require_positive

# A point this close (relative to the domain's extent) to a wall's surface lies on it.
ON_WALL = 1e-9


@dataclass(frozen=True, eq=False)
class Wall:
    """One smooth piece of a 3D boundary: a plane ``normal . x = offset`` (the domain on the
    side ``normal . x <= offset``) or a sphere of ``radius`` about ``centre`` (the domain
    inside it, or outside it when ``cavity``).

    ``distance`` and ``normal`` are those of the whole surface (the plane, the sphere), not
    of the face alone: a box face's edges are where another wall takes over.
    """

    kind: str  # "plane" | "sphere"
    normal_or_centre: np.ndarray  # plane: the outward unit normal; sphere: the centre
    offset_or_radius: float
    cavity: bool = False

    def distance(self, x: np.ndarray) -> np.ndarray:
        """Signed distance of ``(n, 3)`` points to the surface, negative on the domain side."""
        if self.kind == "plane":
            return x @ self.normal_or_centre - self.offset_or_radius
        r = np.linalg.norm(x - self.normal_or_centre, axis=1)
        return self.offset_or_radius - r if self.cavity else r - self.offset_or_radius

    def normal(self, x: np.ndarray) -> np.ndarray:
        """Outward unit normal (out of the domain) at the foot of each point."""
        if self.kind == "plane":
            return np.broadcast_to(self.normal_or_centre, x.shape).copy()
        radial = x - self.normal_or_centre
        radial /= np.maximum(np.linalg.norm(radial, axis=1, keepdims=True), 1e-300)
        return -radial if self.cavity else radial


def box_walls(lower: np.ndarray, upper: np.ndarray) -> tuple[Wall, ...]:
    """The six face planes of a box, ``-x, +x, -y, +y, -z, +z``."""
    walls = []
    for axis in range(3):
        unit = np.eye(3)[axis]
        walls.append(Wall("plane", -unit, -float(lower[axis])))
        walls.append(Wall("plane", unit, float(upper[axis])))
    return tuple(walls)


def box_signed_distance(x: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Exact signed distance to a box's surface (outside: to the nearest face, edge or corner)."""
    centre, half = 0.5 * (lower + upper), 0.5 * (upper - lower)
    q = np.abs(x - centre) - half
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    return outside + np.minimum(q.max(axis=1), 0.0)


def box_surface(lower: np.ndarray, upper: np.ndarray, spacing: float) -> np.ndarray:
    """Points on a box's surface: the lattice of ``round(L / spacing) + 1`` points per side,
    those with a coordinate at a face (edges and corners once each)."""
    counts = np.maximum(np.round((upper - lower) / spacing).astype(int), 1) + 1
    axes = [np.linspace(lower[k], upper[k], counts[k]) for k in range(3)]
    index = np.stack([a.ravel() for a in np.meshgrid(*[np.arange(c) for c in counts],
                                                      indexing="ij")], axis=1)
    on_face = ((index == 0) | (index == counts - 1)).any(axis=1)
    index = index[on_face]
    return np.stack([axes[k][index[:, k]] for k in range(3)], axis=1)


def sphere_surface(centre: np.ndarray, radius: float, spacing: float) -> np.ndarray:
    """About ``4 pi R^2 / spacing^2`` points on a sphere, spread evenly on a Fibonacci
    spiral (equal areas per point; no lattice fits a sphere)."""
    count = max(int(round(4.0 * np.pi * radius**2 / spacing**2)), 12)
    k = np.arange(count) + 0.5
    z = 1.0 - 2.0 * k / count
    azimuth = np.pi * (1.0 + np.sqrt(5.0)) * k
    ring = np.sqrt(1.0 - z * z)
    return centre + radius * np.stack([ring * np.cos(azimuth), ring * np.sin(azimuth), z], 1)


def _solid(name, bbox, walls, volume, feature, signed_distance, surface, symmetry=()):
    def inside(p: np.ndarray) -> np.ndarray:
        return signed_distance(p) <= ON_WALL * float(np.max(bbox[1] - bbox[0]))

    return Domain(name=name, dim=3, bbox=bbox, loops=(), area=float(volume),
                  feature_size=float(feature), inside=inside, walls=walls,
                  signed_distance=signed_distance, surface=surface, symmetry=tuple(symmetry))


def box(length: float = 1.0, origin: Sequence[float] = (0.0, 0.0, 0.0),
        name: str = "box", symmetry: tuple[int, ...] = ()) -> Domain:
    """The cube ``[x0, x0 + L] x [y0, y0 + L] x [z0, z0 + L]``."""
    require_positive(length, "length")
    return _cuboid(_as_triple(origin, "origin"), np.full(3, float(length)), length**3, name,
                   symmetry)


def _cuboid(lower: np.ndarray, sides: np.ndarray, volume: float, name: str,
            symmetry: tuple[int, ...]) -> Domain:
    upper = lower + sides
    return _solid(name, np.array([lower, upper]), box_walls(lower, upper), volume, sides.min(),
                  lambda p: box_signed_distance(p, lower, upper),
                  lambda s: box_surface(lower, upper, s), symmetry)


def octant(length: float = 1.0, width: float | None = None) -> Domain:
    """``[0, L] x [0, W]^2`` (``W`` null: ``L``, the cube) with symmetry planes x = 0,
    y = 0, z = 0 (walls 0, 2, 4 of the box). A box longer in x than across grows the
    x-axis arm of a corner crystal far from the walls at fewer points than the cube
    (Karma and Rappel's 3D lattice is 200 x 200 x 400)."""
    require_positive(length, "length")
    if width is not None:
        require_positive(width, "width")
    across = float(length if width is None else width)
    return _cuboid(np.zeros(3), np.array([float(length), across, across]),
                   length**3 if width is None else length * across**2, "octant", (0, 2, 4))


def sphere(radius: float = 1.0, centre: Sequence[float] = (0.0, 0.0, 0.0)) -> Domain:
    """The closed ball ``|x - centre| <= radius``."""
    require_positive(radius, "radius")
    c = _as_triple(centre, "centre")
    wall = Wall("sphere", c, float(radius))
    return _solid("sphere", np.array([c - radius, c + radius]), (wall,),
                  4.0 / 3.0 * np.pi * radius**3, 2 * radius, wall.distance,
                  lambda s: sphere_surface(c, radius, s))


def box_with_sphere_hole(length: float = 2.0, origin: Sequence[float] = (-1.0, -1.0, -1.0),
                         hole_radius: float = 0.25,
                         hole_centre: Sequence[float] | None = None) -> Domain:
    """A cube with a spherical cavity strictly inside it (the 3D ``square_with_hole``)."""
    require_positive(length, "length")
    require_positive(hole_radius, "hole_radius")
    lower = _as_triple(origin, "origin")
    upper = lower + length
    c = 0.5 * (lower + upper) if hole_centre is None else _as_triple(hole_centre, "hole_centre")
    gap = float(min((c - lower).min(), (upper - c).min())) - hole_radius
    if not gap > 0:
        raise ConfigError(
            f"hole_centre={tuple(c.tolist())}, hole_radius={hole_radius}: the hole must lie "
            f"strictly inside the box [{lower.tolist()}, {upper.tolist()}]")
    hole = Wall("sphere", c, float(hole_radius), cavity=True)

    def signed_distance(p: np.ndarray) -> np.ndarray:
        # Inside: the nearer of the box's faces and the cavity; in the cavity: its distance.
        return np.maximum(box_signed_distance(p, lower, upper), hole.distance(p))

    return _solid("box_with_sphere_hole", np.array([lower, upper]),
                  box_walls(lower, upper) + (hole,),
                  length**3 - 4.0 / 3.0 * np.pi * hole_radius**3, min(2 * hole_radius, gap),
                  signed_distance, lambda s: np.vstack([box_surface(lower, upper, s),
                                                        sphere_surface(c, hole_radius, s)]))


def _as_triple(value: Sequence[float], name: str) -> np.ndarray:
    triple = np.asarray(value, dtype=np.float64)
    if triple.shape != (3,) or not np.isfinite(triple).all():
        raise ConfigError(f"{name} must be three finite numbers (x, y, z), got {value}")
    return triple


# --------------------------------------------------------------------------- schemas


def _zeros() -> list[float]:
    return [0.0, 0.0, 0.0]


@dataclass
class BoxGeometry:
    name: str = "box"
    length: float = 1.0  # side L
    origin: list[float] = field(default_factory=_zeros)  # lower corner (x0, y0, z0)
    mesh_size: float | None = None  # particles=mesh element size; null: particles.spacing


@dataclass
class SphereGeometry:
    name: str = "sphere"
    radius: float = 1.0  # R
    centre: list[float] = field(default_factory=_zeros)
    mesh_size: float | None = None


@dataclass
class BoxWithSphereHoleGeometry:
    name: str = "box_with_sphere_hole"
    length: float = 2.0
    origin: list[float] = field(default_factory=lambda: [-1.0, -1.0, -1.0])
    hole_radius: float = 0.25
    hole_centre: list[float] | None = None  # null: the box's centre
    mesh_size: float | None = None


@dataclass
class OctantGeometry:
    name: str = "octant"
    length: float = 1.0  # [0, L] x [0, W]^2; the faces at the origin are symmetry planes
    width: float | None = None  # W, the extent in y and z; null: length (the cube)
    mesh_size: float | None = None


#: the solids whose walls are all axis planes: their ghosts can be exact mirror images (the 3D
#: particles' flux signs, the lattice band's mirror nodes, the Gauss band's cloud)
AXIS_PLANE_DOMAINS = ("box", "octant")
SOLIDS = {"box": box, "sphere": sphere, "box_with_sphere_hole": box_with_sphere_hole,
          "octant": octant}
SOLID_SCHEMAS = {"box": BoxGeometry, "sphere": SphereGeometry,
                 "box_with_sphere_hole": BoxWithSphereHoleGeometry, "octant": OctantGeometry}
