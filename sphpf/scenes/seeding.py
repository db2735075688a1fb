"""The initial solid of the dendrite scenes (melt everywhere else): one circular seed,
``scene.count`` seeds with their own orientation (random from ``scene.seed``; each point takes
the orientation of its nearest seed, paper Figs. 26-30), or a planar front with small random
perturbations (Fig. 31); and the check that it lies in the domain without filling it.
"""

from __future__ import annotations

import math

import numpy as np

from sphpf import ConfigError


def check_initial_solid(config, domain) -> None:
    """Refuse an initial solid that lies outside the domain or fills all of it (it would
    run to the end with nothing to grow), before anything is built."""
    scene = config.scene
    corners = np.vstack(domain.boundary) if domain.dim == 2 else domain.bbox
    if scene.name == "planar":
        top = float(domain.bbox[1, 1] - domain.bbox[0, 1])
        if scene.height + scene.amplitude >= top:
            raise ConfigError(f"scene.height = {scene.height!r} is not allowed: the front "
                              f"(with scene.amplitude {scene.amplitude!r}) must stay below the "
                              f"domain's height {top:.4g} (geometry={domain.name}: a larger "
                              "domain via geometry.*)")
        return
    key = "scene.centre" if scene.name == "seed" else "scene.centres"
    if scene.name == "seed" and scene.centre is None:
        # the centre is derived, not typed: a refusal names what the user sets to move it
        key = "scene.centre (null: the centre of the domain's bounding box)"
    if scene.name == "seed":
        centres = [scene.centre] if scene.centre is not None else \
            [(0.5 * (domain.bbox[0] + domain.bbox[1])).tolist()]
    else:
        centres = scene.centres or []  # random centres are drawn inside (seeds())
    for centre in centres:
        try:
            point = np.asarray(centre, dtype=float).reshape(2)
        except (TypeError, ValueError):
            raise ConfigError(f"{key} = {centre!r} is not allowed: an [x, y] pair") from None
        if not domain.contains(point[None, :])[0]:
            raise ConfigError(f"{key} = {point.tolist()} is not allowed: outside the domain "
                              f"(geometry={domain.name}): set scene.centre=[x, y] inside it")
        farthest = float(np.max(np.linalg.norm(corners - point, axis=1)))
        if scene.radius >= farthest:
            raise ConfigError(f"scene.radius = {scene.radius!r} is not allowed: the seed at "
                              f"{point.tolist()} covers the whole domain (geometry="
                              f"{domain.name}, its farthest point {farthest:.4g} away): a "
                              "smaller scene.radius or a larger domain (geometry.*)")


def phase_profile(signed_distance: np.ndarray, width: float) -> np.ndarray:
    """psi from the signed distance to the interface (< 0 inside the solid)."""
    if width <= 0.0:
        return (signed_distance < 0.0).astype(float)
    return 0.5 * (1.0 - np.tanh(signed_distance / width))


def seeds(config, domain) -> tuple[np.ndarray, np.ndarray]:
    """Seed centres (k, 2) and their orientations theta0 [rad] (k,)."""
    scene = config.scene
    theta0 = math.radians(config.model.theta0)
    if scene.name == "seed":
        centre = np.asarray(scene.centre if scene.centre is not None
                            else 0.5 * (domain.bbox[0] + domain.bbox[1]), dtype=float)
        if not domain.contains(centre[None, :])[0]:
            raise ConfigError(f"scene.centre = {centre.tolist()} is not allowed: outside the "
                              f"domain {domain.name!r}")
        return centre[None, :], np.array([theta0])
    rng = np.random.default_rng(scene.seed)
    if scene.centres is not None:
        centres = np.asarray(scene.centres, dtype=float).reshape(-1, 2)
        outside = ~domain.contains(centres)
        if outside.any():
            raise ConfigError(f"scene.centres = {centres[outside].tolist()} is not allowed: "
                              f"outside the domain {domain.name!r}")
        return centres, rng.uniform(0.0, 2.0 * np.pi / config.model.mode, len(centres))
    centres = []
    for _ in range(10_000):
        if len(centres) == scene.count:
            break
        c = rng.uniform(domain.bbox[0], domain.bbox[1])
        if not domain.contains(c[None, :])[0] or \
                domain.distance_to_boundary(c[None, :])[0] < scene.min_gap:
            continue
        if all(np.hypot(*(c - other)) >= scene.min_gap for other in centres):
            centres.append(c)
    if len(centres) < scene.count:
        raise ConfigError(f"scene.count = {scene.count} seeds do not fit {scene.min_gap} apart "
                          f"(scene.min_gap) in the domain {domain.name!r}")
    return np.array(centres), rng.uniform(0.0, 2.0 * np.pi / config.model.mode, scene.count)


def initial_psi(config, domain, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Initial psi on the points ``x``, the seed centres and the per-point orientation."""
    scene = config.scene
    if scene.name == "planar":
        rng = np.random.default_rng(scene.seed)
        x0, width = domain.bbox[0, 0], float(domain.bbox[1, 0] - domain.bbox[0, 0])
        front = np.full(len(x), domain.bbox[0, 1] + scene.height)
        for k in range(1, scene.modes + 1):
            front += scene.amplitude / math.sqrt(scene.modes) * rng.normal() * \
                np.cos(k * np.pi * (x[:, 0] - x0) / width + rng.uniform(0, 2 * np.pi))
        theta0 = np.full(len(x), math.radians(config.model.theta0))
        return phase_profile(x[:, 1] - front, scene.width), np.empty((0, 2)), theta0
    centres, orientations = seeds(config, domain)
    distance = np.linalg.norm(x[:, None, :] - centres[None, :, :], axis=2)
    nearest = np.argmin(distance, axis=1)
    psi = phase_profile(distance.min(axis=1) - scene.radius, scene.width)
    return psi, centres, orientations[nearest]


def seed_centres(config, domain) -> np.ndarray:
    """The seed centres (k, 2) of the scene: none for the planar front."""
    if config.scene.name == "planar":
        return np.empty((0, 2))
    return seeds(config, domain)[0]
