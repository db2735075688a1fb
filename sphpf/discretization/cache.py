"""A content-addressed cache of the particle discretization (set-up paid once per sweep).

A discretization depends on the geometry, particles, kernel and boundary keys, on the particle
spacing actually used and on the code that builds it; never on the model, the scene's initial
fields, a seed's orientation or dt. :func:`cache_key` hashes exactly those, so every member of
a sweep over model values reuses one entry: particles (with their mesh), ghosts and their
value map, the interpolants after the refit, the Laplacian weights, each row's gamma, and the
forward-Euler report of the folded Laplacian (:func:`sphpf.stability.forward_euler_report`,
the costly part of the step bounds), which depends on the discretization alone.

An entry is ``<cache.dir>/<key>.npz`` (arrays, with the key inside) plus
``<key>.spectrum.json`` once a scene has asked for the spectrum. Both are written to a
temporary name and moved into place with ``os.replace``, so a reader never sees half a file
and concurrent sweep members race harmlessly. A load checks the stored key and every
array's shape against the others; anything else counts as a miss and is rebuilt.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import os
import tempfile
import zipfile
from functools import cache
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from sphpf.approx import Interpolants
from sphpf.boundary.maps import GhostMap
from sphpf.geometry.domain import Mesh
from sphpf.particles import ParticleSet
from sphpf.stability import StabilityReport

log = logging.getLogger(__name__)

FORMAT = 1  # bump when the stored layout changes
# the code whose output an entry holds: an edit to any of these misses every old entry
SOURCES = ("discretization", "approx", "boundary", "geometry", "particles.py", "operators.py",
           "neighbors.py", "lattice.py", "stability.py")
UNUSED_PARTICLE_KEYS = ("n",)  # particles per side of the peaks scene's own lattice


@cache
def code_digest() -> str:
    """sha256 over the source of the modules that build a discretization."""
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for name in SOURCES:
        for path in sorted((root / name).rglob("*.py")) if (root / name).is_dir() \
                else [root / name]:
            digest.update(path.relative_to(root).as_posix().encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


def _plain(section) -> dict:
    return dataclasses.asdict(section) if dataclasses.is_dataclass(section) else dict(section)


def cache_key(config, spacing: float, stencil: str = "plain") -> str:
    """Hash of the keys a discretization depends on, of ``spacing``, the one used, and of
    ``stencil``, the moment correction applied (:mod:`sphpf.discretization.moments3d`)."""
    particles = _plain(config.particles)
    inputs = {
        "format": FORMAT,
        "code": code_digest(),
        "geometry": _plain(config.geometry),
        "particles": {k: v for k, v in particles.items() if k not in UNUSED_PARTICLE_KEYS},
        "kernel": _plain(config.kernel),
        "boundary": _plain(config.boundary),
        "spacing": float(spacing),
    }
    if stencil != "plain":  # a plain stencil's key stays as it was before corrections existed
        inputs["stencil"] = stencil
    text = json.dumps(inputs, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def writable(directory: str | os.PathLike) -> bool:
    """Whether entries can be written under ``directory`` (made if missing); if not, a
    warning naming ``cache.dir``: the run goes on without the cache."""
    try:
        Path(directory).mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=directory):
            pass
        return True
    except OSError as err:
        log.warning("cache.dir = %r cannot be written (%s): running without the "
                    "discretization cache", str(directory), err.strerror or err)
        return False


def _atomic_write(path: Path, write) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as stream:
            write(stream)
        os.chmod(temporary, 0o644)  # mkstemp's 0600 would hide the entry from other users
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def _stored(path: Path, write) -> None:
    """:func:`_atomic_write`, or a warning when the directory refuses it (it was writable
    when the run began: a full disk, permissions changed); the run goes on either way."""
    try:
        _atomic_write(path, write)
    except OSError as err:
        log.warning("cache.dir: %s could not be written (%s): the run goes on without "
                    "storing it", path, err.strerror or err)


def store(path: Path, key: str, particles: ParticleSet, ghosts: GhostMap,
          interp: Interpolants, weights: np.ndarray, gamma: np.ndarray | None) -> None:
    """Write one entry (atomically; a directory that refuses it is a warning)."""
    g = sp.csr_matrix(ghosts.matrix)
    arrays = {
        "key": np.array(key), "spacing": np.array(particles.spacing),
        "x": particles.x, "volume": particles.volume, "kind": particles.kind,
        "parent": particles.parent, "is_boundary": particles.is_boundary,
        "ghost_x": ghosts.x, "ghost_parent": ghosts.parent, "ghost_normal": ghosts.normal,
        "ghost_layer": ghosts.layer, "ghost_data": g.data, "ghost_indices": g.indices,
        "ghost_indptr": g.indptr, "family": np.array(interp.family), "h": np.array(interp.h),
        "indptr": interp.indptr, "indices": interp.indices, "N": interp.N, "dN": interp.dN,
        "condition": interp.condition, "reproduction_error": interp.reproduction_error,
        "weights": weights,
    }
    if gamma is not None:
        arrays["gamma"] = gamma
    mesh = particles.mesh
    if mesh is not None:
        arrays.update(mesh_nodes=mesh.nodes, mesh_triangles=mesh.triangles,
                      mesh_segments=mesh.segments, mesh_boundary_nodes=mesh.boundary_nodes,
                      mesh_size=np.array(mesh.mesh_size), mesh_tetrahedra=mesh.tetrahedra)
    _stored(path, lambda stream: np.savez(stream, **arrays))


def _consistent(a: dict, key: str) -> bool:
    n, n_ghost, nnz = len(a["x"]), len(a["ghost_x"]), int(a["indptr"][-1])
    return (str(a["key"]) == key and a["indptr"].shape == (n + 1,)
            and a["indices"].shape == a["N"].shape == a["weights"].shape == (nnz,)
            and a["dN"].shape[1:] == (nnz,) and a["volume"].shape == (n,)
            and a["ghost_indptr"].shape == (n_ghost + 1,)
            and a["ghost_data"].shape == a["ghost_indices"].shape
            and ("gamma" not in a or a["gamma"].shape == (n,))
            and (nnz == 0 or int(a["indices"].max()) < n + n_ghost))


def load(path: Path, key: str):
    """``(particles, ghosts, interp, weights, gamma)`` of an entry, or None (a miss)."""
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as stored:
            a = {name: stored[name] for name in stored.files}
        if not _consistent(a, key):
            raise ValueError("stored key or array shapes do not match")
    except (OSError, ValueError, KeyError, IndexError, EOFError, zipfile.BadZipFile) as err:
        log.warning("discretization cache entry %s is unusable (%s): rebuilding", path, err)
        return None
    mesh = Mesh(a["mesh_nodes"], a["mesh_triangles"], a["mesh_segments"],
                a["mesh_boundary_nodes"], float(a["mesh_size"]),
                a.get("mesh_tetrahedra", np.zeros((0, 4), dtype=np.int64))) \
        if "mesh_nodes" in a else None
    particles = ParticleSet(a["x"], a["volume"], a["kind"], a["parent"], a["is_boundary"],
                            float(a["spacing"]), mesh)
    n, n_ghost = len(a["x"]), len(a["ghost_x"])
    matrix = sp.csr_matrix((a["ghost_data"], a["ghost_indices"], a["ghost_indptr"]),
                           shape=(n_ghost, n))
    ghosts = GhostMap(a["ghost_x"], a["ghost_parent"], a["ghost_normal"], a["ghost_layer"],
                      matrix)
    interp = Interpolants(str(a["family"]), float(a["h"]), a["indptr"], a["indices"], a["N"],
                          a["dN"], a["condition"], a["reproduction_error"])
    return particles, ghosts, interp, a["weights"], a.get("gamma")


def spectrum_path(path: Path) -> Path:
    return path.with_name(path.name.removesuffix(".npz") + ".spectrum.json")


def load_spectrum(path: Path) -> StabilityReport | None:
    try:
        fields = json.loads(spectrum_path(path).read_text())
        return StabilityReport(**fields)
    except (OSError, ValueError, TypeError):
        return None


def store_spectrum(path: Path, report: StabilityReport) -> None:
    text = json.dumps(dataclasses.asdict(report))  # floats round-trip exactly (repr)
    _stored(spectrum_path(path), lambda stream: stream.write(text.encode()))
