"""gmsh triangulations of a domain (gmsh is imported lazily: only meshing needs it).

:func:`mesh` gives the paper's mesh-vertex particles (Fig. 7b) and the triangles whose Gauss
points are the refinement particles (Fig. 7c); in 3D, tetrahedra (OpenCASCADE solids).
"""

from __future__ import annotations

import numpy as np

from sphpf import ConfigError
from sphpf.geometry.curves import Loop, bezier_spans, cross2
from sphpf.geometry.domain import Domain, Mesh, check_size


def mesh(domain: Domain, mesh_size: float, structured: bool = False) -> Mesh:
    """Triangulate a domain with gmsh (headless).

    Parameters
    ----------
    domain : Domain
    mesh_size : float
        Target element size (> 0, at most ``domain.feature_size / 4``).
    structured : bool
        True for a transfinite (structured, alternating-diagonal) mesh; only for a square.

    Returns
    -------
    Mesh
        For the 1D bar: its nodes as ``(n, 1)`` and its segments.

    Raises
    ------
    ValueError
        For a bad ``mesh_size`` or a ``structured`` request on a domain other than a square.
    ImportError
        When gmsh cannot be imported (the message names the system packages it needs).
    """
    check_size(domain, mesh_size, "mesh_size")
    if structured and domain.name != "square":
        raise ConfigError(
            f"structured=True is only available for the square, not for '{domain.name}'"
        )
    gmsh = import_gmsh()
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        # One uniform size everywhere: the particle spacing is the mesh size.
        gmsh.option.setNumber("Mesh.MeshSizeMin", mesh_size)
        gmsh.option.setNumber("Mesh.MeshSizeMax", mesh_size)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.option.setNumber("Mesh.Algorithm", 6)  # Frontal-Delaunay: well-shaped triangles
        gmsh.model.add(domain.name)
        if domain.dim == 1:
            return _mesh_bar(gmsh, domain, mesh_size)
        if domain.dim == 3:
            return _mesh_solid(gmsh, domain, mesh_size)
        return _mesh_surface(gmsh, domain, mesh_size, structured)
    finally:
        gmsh.finalize()


def import_gmsh():
    try:
        import gmsh
    except (ImportError, OSError) as error:  # the wheel links system GL/X libraries
        raise ImportError(
            "gmsh could not be imported (" + str(error) + "). Its wheel needs system libraries; "
            "on Debian/Ubuntu: apt-get install -y libglu1-mesa libgl1 libxcursor1 libxft2 "
            "libxinerama1 libfontconfig1 libx11-6"
        ) from error
    return gmsh


def _mesh_bar(gmsh, domain: Domain, mesh_size: float) -> Mesh:
    length = float(domain.bbox[1, 0])
    start = gmsh.model.geo.addPoint(0.0, 0.0, 0.0)
    end = gmsh.model.geo.addPoint(length, 0.0, 0.0)
    line = gmsh.model.geo.addLine(start, end)
    gmsh.model.geo.synchronize()
    gmsh.model.mesh.setTransfiniteCurve(line, int(round(length / mesh_size)) + 1)
    gmsh.model.mesh.generate(1)
    nodes, index_of_tag = _nodes(gmsh)
    segments = index_of_tag[gmsh.model.mesh.getElementsByType(1)[1]].reshape(-1, 2)
    nodes, segments = _compress(nodes[:, :1], segments)
    # The ends of a bar are the nodes that belong to one segment only.
    counts = np.bincount(segments.ravel(), minlength=len(nodes))
    return Mesh(
        nodes=nodes,
        triangles=np.zeros((0, 3), dtype=np.int64),
        segments=segments,
        boundary_nodes=np.flatnonzero(counts == 1).astype(np.int64),
        mesh_size=float(mesh_size),
    )


def _mesh_surface(gmsh, domain: Domain, mesh_size: float, structured: bool) -> Mesh:
    geo = gmsh.model.geo
    curve_loops = []
    outer_curves = []
    for loop in domain.loops:
        curves = _add_loop_curves(geo, loop)
        outer_curves = outer_curves or curves
        curve_loops.append(geo.addCurveLoop(curves))
    surface = geo.addPlaneSurface(curve_loops)
    geo.synchronize()
    if structured:
        nodes_per_side = int(round(domain.feature_size / mesh_size)) + 1
        for curve in outer_curves:
            gmsh.model.mesh.setTransfiniteCurve(curve, nodes_per_side)
        gmsh.model.mesh.setTransfiniteSurface(surface, "Alternate")
    gmsh.model.mesh.generate(2)
    nodes, index_of_tag = _nodes(gmsh)
    triangles = index_of_tag[gmsh.model.mesh.getElementsByType(2)[1]].reshape(-1, 3)
    segments = index_of_tag[gmsh.model.mesh.getElementsByType(1)[1]].reshape(-1, 2)
    if len(triangles) == 0:
        raise ConfigError(f"mesh_size={mesh_size}: gmsh produced no triangles for '{domain.name}'")
    # Geometric points (circle centres, Bezier control points) are nodes of no triangle.
    nodes, triangles, segments = _compress(nodes[:, :2], triangles, segments)
    first, second, third = (nodes[triangles[:, k]] for k in range(3))
    twice_area = cross2(second - first, third - first)
    clockwise = twice_area < 0
    triangles[clockwise] = triangles[clockwise][:, [0, 2, 1]]
    return Mesh(
        nodes=nodes,
        triangles=triangles,
        segments=segments,
        boundary_nodes=np.unique(segments),
        mesh_size=float(mesh_size),
    )


def _mesh_solid(gmsh, domain: Domain, mesh_size: float) -> Mesh:
    """Tetrahedra of a 3D domain: its walls as OpenCASCADE solids (a box, a ball, a box with
    a ball cut out), so the surface nodes lie on the exact sphere."""
    occ = gmsh.model.occ
    planes = [w for w in domain.walls if w.kind == "plane"]
    balls = [w for w in domain.walls if w.kind == "sphere"]
    if planes:
        lower, upper = domain.bbox
        volume = occ.addBox(*lower, *(upper - lower))
        for hole in balls:  # cavities: cut out of the box
            cut = occ.addSphere(*hole.normal_or_centre, hole.offset_or_radius)
            (volume,) = [tag for _, tag in occ.cut([(3, volume)], [(3, cut)])[0]]
    else:
        (ball,) = balls
        occ.addSphere(*ball.normal_or_centre, ball.offset_or_radius)
    occ.synchronize()
    gmsh.model.mesh.generate(3)
    nodes, index_of_tag = _nodes(gmsh)
    tetrahedra = index_of_tag[gmsh.model.mesh.getElementsByType(4)[1]].reshape(-1, 4)
    triangles = index_of_tag[gmsh.model.mesh.getElementsByType(2)[1]].reshape(-1, 3)
    if len(tetrahedra) == 0:
        raise ConfigError(f"mesh_size={mesh_size}: gmsh produced no tetrahedra for "
                          f"'{domain.name}'")
    nodes, tetrahedra, triangles = _compress(nodes, tetrahedra, triangles)
    edges = nodes[tetrahedra[:, 1:]] - nodes[tetrahedra[:, :1]]
    negative = np.linalg.det(edges) < 0
    tetrahedra[negative] = tetrahedra[negative][:, [0, 2, 1, 3]]
    return Mesh(nodes=nodes, triangles=triangles, segments=np.zeros((0, 2), dtype=np.int64),
                boundary_nodes=np.unique(triangles), mesh_size=float(mesh_size),
                tetrahedra=tetrahedra)


def _add_loop_curves(geo, loop: Loop) -> list[int]:
    """Add one loop's exact curves to gmsh's built-in kernel; return the curve tags in order."""
    if loop.kind == "polygon":
        points = [geo.addPoint(x, y, 0.0) for x, y in loop.points]
        return [geo.addLine(points[k], points[(k + 1) % len(points)]) for k in range(len(points))]
    if loop.kind == "circle":
        (cx, cy), r = loop.points[0], loop.radius
        centre = geo.addPoint(cx, cy, 0.0)
        # The built-in kernel's arcs must span less than pi: four quarter arcs.
        rim = [
            geo.addPoint(cx + r * np.cos(a), cy + r * np.sin(a), 0.0)
            for a in np.arange(4) * np.pi / 2
        ]
        return [geo.addCircleArc(rim[k], centre, rim[(k + 1) % 4]) for k in range(4)]
    if loop.kind == "spline":
        beziers = bezier_spans(loop.points)
        ends = [geo.addPoint(x, y, 0.0) for x, y in beziers[:, 0]]
        curves = []
        for k, span in enumerate(beziers):
            handles = [geo.addPoint(x, y, 0.0) for x, y in span[1:3]]
            curves.append(geo.addBezier([ends[k], *handles, ends[(k + 1) % len(ends)]]))
        return curves
    raise ValueError(f"unknown loop kind {loop.kind!r}")


def _nodes(gmsh) -> tuple[np.ndarray, np.ndarray]:
    """All mesh nodes and a lookup array from gmsh node tag to row index (tags are not indices)."""
    tags, coords, _ = gmsh.model.mesh.getNodes()
    tags = tags.astype(np.int64)
    index_of_tag = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    index_of_tag[tags] = np.arange(len(tags))
    return coords.reshape(-1, 3), index_of_tag


def _compress(nodes: np.ndarray, cells: np.ndarray, *others: np.ndarray):
    """Keep only the nodes ``cells`` uses; renumber ``cells`` and ``others`` to match."""
    used = np.unique(cells)
    new_index = np.full(len(nodes), -1, dtype=np.int64)
    new_index[used] = np.arange(len(used))
    return (np.ascontiguousarray(nodes[used], dtype=np.float64), new_index[cells]) + tuple(
        new_index[o] for o in others
    )
