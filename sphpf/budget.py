"""What a run will cost before it is built: memory per particle against what the machine
has, and the neighbours a support radius holds against the terms of a basis. Plain
functions, used by the checks of :mod:`sphpf.config` and :mod:`sphpf.discretization`."""

from __future__ import annotations

import itertools
import math
import os

# What one particle costs in memory through the build and the loop: neighbour lists, the
# weights N, dN/dx, dN/dy and the Laplacian (~20-30 neighbours at h = 2.5 spacings), the local
# systems of the build and the fields. Measured on the default job (disk, mesh, RBF-GE):
# peak resident memory 399 MB at 21,749 points and 463 MB at 43,836, a slope of 2.9 kB per
# point over a ~330 MB base; 8 kB leaves room for the build's transients at larger counts.
BYTES_PER_PARTICLE = 8_000


def bytes_per_particle(h: float, dim: int) -> float:
    """:data:`BYTES_PER_PARTICLE` scaled by the neighbours a support of ``h`` spacings holds
    in ``dim`` against 2D (the pair arrays dominate): in 3D at h = 2.5, 65 against 21, so
    about 3x (the same in 1D and 2D)."""
    return BYTES_PER_PARTICLE * max(1.0, lattice_neighbours(h, dim) / lattice_neighbours(h, 2))


def memory_limit() -> int:
    """Bytes a run may plan to use: the memory available now (Linux), else the physical."""
    try:
        with open("/proc/meminfo") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def basis_terms(family: str, degree: int, dim: int) -> int:
    """Points a center's stencil needs: the polynomial basis (RBF augmentation, MLS basis),
    and at least dim + 1 (a gradient) for every family."""
    return max(math.comb(degree + dim, dim), dim + 1)


def lattice_neighbours(h: float, dim: int) -> int:
    """Lattice points (unit spacing, the centre included) strictly inside radius ``h``: a
    kernel vanishes at h, so a point at exactly h carries no weight."""
    r = int(math.floor(h))
    axis = range(-r, r + 1)
    return sum(1 for point in itertools.product(axis, repeat=dim)
               if sum(i * i for i in point) < h * h)
