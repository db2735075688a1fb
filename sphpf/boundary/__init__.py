"""Zero-flux ghost particles from the boundary particles (paper section 2.2.3, Eqs. 84-90).

The construction, done once in pre-processing:

1. The background book-keeping grid (cell size ~ the spacing): the cells that hold a
   boundary particle ("boundary-embedded" cells) and a band of ``band`` cells around them.
2. On the vertices ``x_e`` of those cells, the unsigned distance ``phi(x_e)`` to the
   boundary traced by the boundary particles (Eq. 85): to the nearest particle or to a chord
   joining it to a neighbouring boundary particle. Chords meeting at a sharp turn mark a
   corner; the chains of chords between corners are the smooth pieces of the boundary.
3. A normal line at each boundary particle from the unsigned distance: the leading
   eigenvector of the structure tensor ``sum w phi^2 grad(phi) grad(phi)^T`` over the nearby
   vertices. ``grad(phi)`` flips across the boundary; its outer product does not.
4. Inside and outside probe particles ``x_B -/+ delta_1 m`` along that line (Eqs. 87-88).
   Which side is inside is read from the domain particles: the interior particles near
   ``x_B`` lie on the inside. (The paper leaves this choice implicit; the particles are the
   one description of "inside" a meshfree method always has.)
5. Each vertex takes the sign of its nearest boundary particle's nearer probe: ``Phi = -phi``
   when it is closer to the inside probe, ``+phi`` otherwise (Eq. 86).
6. The outward normal ``n = grad(Phi) / |grad(Phi)|`` at ``x_B``, from a weighted
   least-squares quadratic fit of the signed distance on the nearby vertices of the
   particle's own smooth piece (so a corner does not tilt its neighbours' normals), and one
   ghost per boundary particle at ``x_v = x_B + delta_2 n`` (Eq. 89).

At every step the ghost takes its parent's value, ``f(x_v) = f(x_B)`` (Eq. 90), which makes
``grad f . n = 0`` at the boundary (Eq. 91): :func:`sphpf.boundary.ghosts.copy_parents`.

``signed=False`` stops after step 3 and orients each normal line away from the centroid of
the boundary particles, the only "outward" an unsigned distance has: right on the outer
boundary of a star-shaped domain, wrong at a cavity, whose ghosts land inside the domain
(the failure of the paper's Fig. 5).

Modules:

- :mod:`~sphpf.boundary.distance`: steps 1-3, 5-6: distance field, normal lines, signed
  distance and its gradient
- :mod:`~sphpf.boundary.ghosts`: ghost placement (step 6) and particle sets with ghosts
- :mod:`~sphpf.boundary.walls`: the 3D ghosts and their maps, from a 3D domain's exact
  walls (normals and mirror points need no distance grid there)
- :mod:`~sphpf.boundary.maps`: the ghosts' value maps ``f_ghost = G f_domain`` of
  ``boundary.ghosts``, registered below
"""

from __future__ import annotations

# mirror: layers of ghosts out to the support radius, each valued by interpolation at its
# mirror point inside (maps.mirror_map); image: the near-wall particles reflected across the
# wall (maps.image_map); parent: one ghost per boundary particle carrying its parent's value
# (maps.parent_map, Eqs. 89-90)
GHOST_MODES = ("mirror", "image", "parent")
