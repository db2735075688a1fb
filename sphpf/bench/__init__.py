"""``python -m sphpf.bench``: how fast this machine runs sphpf, against what it could.

One run measures, on lattice particles in a square (``--geometry square``, the default) or a
cube (``--geometry box``, 3D) (``sphpf.particles.DISTRIBUTIONS['lattice']``, mirror ghosts,
``--kernel``, default MLS-S4, which builds 10^6 particles in minutes where near-flat RBF-GE
takes far longer):

- a STREAM-style triad ``a = b + s c`` (Numba, all threads) on arrays larger than the last
  cache level: the bandwidth the steps are compared with;
- per kind and size: ``pf`` (a phase-field step: Eq. 37 and one heat step, Eq. 38), ``heat``
  (a heat step alone), ``matrix`` (a heat step ``T += dt L T`` by the folded Laplacian as a
  sparse matrix, as scene ``heat`` steps in 2D and 3D), ``fd`` (the finite-difference
  baseline's phase-field step on as many cells: Kobayashi's in 2D, Karma and Rappel's
  19-point one in 3D, :mod:`sphpf.solvers.fd3d`) and, Karma and Rappel's model on the
  lattice bands (:mod:`sphpf.bench.band`), ``band`` (the geometry's band: the 2D band in
  the square, the 3D band in the octant) and ``band2d`` (in 3D runs: the 2D band beside
  the 3D one, so that one run compares them): seconds per step (best of ``--repeats``),
  pair updates per second (stencil pairs per step over the time; the phase-field kinds
  also node updates per second), the bytes a step must move at least (every array it reads
  or writes once, at its actual dtype) and that rate as a fraction of the triad's;
- the discretization's build time per centre, its neighbours per particle and the bytes
  per particle of its interpolant set, the spectrum check's time (the stability bound), and
  the peak resident memory per particle (each size in its own process);
- the Numba compile time of a first step with an empty ``NUMBA_CACHE_DIR`` (a subprocess);
- how long the memory guard takes to refuse a hostile spacing (the disk at 1e-6).

Writes ``benchmark.json`` and ``benchmark.md`` into ``--out``. Sizes: ``--sizes 1e4,1e5``
(default; ``1e6`` on request).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from numba import get_num_threads, njit, prange

from sphpf import ConfigError
from sphpf.approx import FAMILIES
from sphpf.bench.band import measure_band, measure_fd3d
from sphpf.bench.timing import best_seconds
from sphpf.config import Config, DiskGeometry, KernelConfig, ParticlesConfig, SquareGeometry
from sphpf.discretization.build import discretize
from sphpf.geometry.solids import BoxGeometry
from sphpf.models.kobayashi import KobayashiParams
from sphpf.scenes.dendrite import SeedScene
from sphpf.scenes.heat import HeatScene
from sphpf.solvers import fd
from sphpf.solvers.sph_pfm import Stepper
from sphpf.stability import forward_euler_report

KINDS = ("pf", "heat", "matrix", "fd", "band", "band2d")
#: the kinds each ``--geometry`` measures by default (3D: no particle pf step in the bench)
GEOMETRY_KINDS = {"square": ("pf", "heat", "matrix", "fd"),
                  "box": ("matrix", "fd", "band", "band2d")}
#: the kinds a ``--geometry`` also takes on request (``--kinds``)
EXTRA_KINDS = {"square": ("band",), "box": ()}
TRIAD_DOUBLES = 1 << 26  # 3 arrays of 512 MiB: past any last-level cache


@njit(cache=True, parallel=True)
def _triad(a, b, c, scalar):
    for i in prange(a.shape[0]):
        a[i] = b[i] + scalar * c[i]


def triad_bandwidth(doubles: int = TRIAD_DOUBLES, repeats: int = 5) -> float:
    """Best triad rate in bytes per second (STREAM counts 3 x 8 bytes an element)."""
    a, b, c = np.zeros(doubles), np.ones(doubles), np.full(doubles, 2.0)
    _triad(a, b, c, 3.0)
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        _triad(a, b, c, 3.0)
        best = min(best, time.perf_counter() - start)
    return 3 * 8 * doubles / best


def bench_config(n: int, kernel: str, geometry: str = "square") -> Config:
    """The seed scene on a unit square of lattice particles, about ``n`` of them, or the heat
    scene in the unit cube (``geometry="box"``)."""
    if geometry == "box":
        scene, domain, spacing = HeatScene(), BoxGeometry(length=1.0), 1.0 / (n ** (1 / 3) - 1)
    else:
        scene, domain, spacing = SeedScene(), SquareGeometry(length=1.0), 1.0 / (math.sqrt(n) - 1)
    config = Config(scene=scene, geometry=domain,
                    kernel=KernelConfig(family=kernel, degree=FAMILIES[kernel].default_degree,
                                        h=FAMILIES[kernel].default_h),
                    particles=ParticlesConfig(distribution="lattice", spacing=spacing))
    config.cache.enabled = False
    return config


def peak_rss() -> int:
    """This process's peak resident bytes (VmHWM: unlike ru_maxrss, not inherited from the
    parent across fork and exec)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) * 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def _nbytes(*arrays) -> int:
    return int(sum(a.nbytes for a in arrays))


def particle_bytes(stepper: Stepper, kind: str) -> int:
    """Bytes a step reads or writes at least once, from the stepper's own arrays."""
    ops, n = stepper.ops, stepper.ops.n_domain
    pairs = (ops.indptr, stepper._indices)
    ghosts = _nbytes(ops.ghost_indptr, ops.ghost_indices, ops.ghost_weights)
    if kind == "heat":  # T, its lap weights; T_new written
        return _nbytes(*pairs, stepper._lap, stepper.T, stepper._T_new) + ghosts
    return (_nbytes(*pairs, stepper._dNdx, stepper._dNdy, stepper._lap, stepper.psi,
                    stepper.T, stepper._coef, stepper._psi_new, stepper._T_new, stepper._dpsi,
                    stepper._rotation[:n], stepper._level) + 4 * ghosts)


def interpolant_bytes(ops) -> int:
    """The bytes of a discretization's rows as the flat operators store them: pairs, the x
    and y gradient weights, the Laplacian weights, ghosts (in 3D too: the z weights, which
    a 3D phase field would add, are not kept yet)."""
    return _nbytes(ops.indptr, ops.indices, ops.dNdx, ops.dNdy, ops.laplacian,
                   ops.ghost_indptr, ops.ghost_indices, ops.ghost_weights)


def matrix_step(matrix, T: np.ndarray, dt: float, repeats: int) -> dict:
    """``T += dt L T`` (scene ``heat``'s step, :func:`sphpf.solvers.linear.forward_euler`)
    timed, with the bytes it moves at least: the matrix once, T read and written."""
    def step():
        T[:] = T + dt * (matrix @ T)

    inner = max(3, int(2e6 // max(matrix.nnz, 1)))
    seconds = best_seconds(step, repeats, inner)
    return {"size": matrix.shape[0], "seconds_per_step": seconds,
            "pair_updates_per_second": matrix.nnz / seconds,
            "bytes_per_step": _nbytes(matrix.data, matrix.indices, matrix.indptr) + 3 * T.nbytes}


def measure_particles(n: int, kinds, kernel: str, repeats: int, spectrum: bool,
                      geometry: str) -> dict:
    """The discretization's build, its rows and the particle kinds' steps at one size."""
    start = time.perf_counter()
    disc = discretize(bench_config(n, kernel, geometry))
    build = time.perf_counter() - start
    ops = disc.ops
    x, count = disc.particles.x, ops.n_domain
    out = {"particles": count, "pairs": int(ops.indptr[-1]), "build_seconds": build,
           "build_seconds_per_centre": build / count,
           "neighbours_per_particle": ops.indptr[-1] / count,
           "interpolant_bytes_per_particle": interpolant_bytes(ops) / count}
    laplacian = None
    if spectrum:  # the fold timed with the spectrum, as a run pays it
        start = time.perf_counter()
        laplacian = ops.folded_laplacian()
        report = forward_euler_report(laplacian)
        out.update(spectrum_seconds=time.perf_counter() - start, spectrum_method=report.method)
    if "matrix" in kinds:
        laplacian = ops.folded_laplacian() if laplacian is None else laplacian
        out["matrix"] = matrix_step(laplacian, np.ones(count), 1e-9, repeats)
    particle_kinds = [k for k in kinds if k in ("pf", "heat")]
    if particle_kinds:
        r = np.hypot(x[:, 0] - 0.5, x[:, 1] - 0.5)
        psi0 = 0.5 * (1.0 - np.tanh((r - 0.1) / 0.02))  # a seed: every term of Eq. 37 works
        stepper = Stepper(ops, KobayashiParams(), psi0, np.zeros(count), 1e-6)
        inner = max(3, int(2e6 // max(count, 1)))
        for kind in particle_kinds:
            step = stepper.step if kind == "pf" else stepper.heat_step
            seconds = best_seconds(step, repeats, inner)
            out[kind] = {"size": count, "seconds_per_step": seconds,
                         "pair_updates_per_second": ops.indptr[-1] / seconds,
                         "bytes_per_step": particle_bytes(stepper, kind)}
    return out


def measure_fd(n: int, repeats: int, geometry: str) -> dict:
    """The finite-difference baseline's step on about ``n`` cells."""
    if geometry == "box":
        return measure_fd3d(n, repeats)
    cells = int(round(math.sqrt(n)))
    dx = 1.0 / cells
    xc = (np.arange(cells) + 0.5) * dx
    r = np.hypot(*np.meshgrid(xc - 0.5, xc - 0.5))
    state = fd.new_state(0.5 * (1.0 - np.tanh((r - 0.1) / 0.02)), np.zeros_like(r))
    seconds = best_seconds(lambda: fd.step(state, KobayashiParams(), dx, 1e-6, 9), repeats,
                    max(3, int(2e6 // cells**2)))
    fields = (state.psi, state.T, state.psi_new, state.T_new, state.eps2, state.flux_a,
              state.flux_b, state.heat_coefficient)
    # the coefficient arrays are written by one pass and read by the next: twice
    return {"size": cells * cells, "seconds_per_step": seconds,
            "pair_updates_per_second": 8 * cells * cells / seconds,
            "bytes_per_step": _nbytes(*fields) + _nbytes(*fields[4:])}


def measure_size(n: int, kinds, kernel: str, repeats: int, spectrum: bool,
                 geometry: str = "square") -> dict:
    """Everything measured at one size (run in its own process for its peak memory)."""
    out: dict = {"kernel": kernel, "geometry": geometry}
    on_particles = any(k in ("pf", "heat", "matrix") for k in kinds)
    if on_particles:  # compiled (or loaded from Numba's cache) first: the build time per
        # centre and the memory above start are the build's; compile time is measured apart
        discretize(bench_config(400, kernel, geometry))
    base_rss = peak_rss()
    if on_particles:
        out.update(measure_particles(n, kinds, kernel, repeats, spectrum, geometry))
    if "fd" in kinds:
        out["fd"] = measure_fd(n, repeats, geometry)
    if "band" in kinds:
        out["band"] = measure_band(n, repeats, 3 if geometry == "box" else 2)
    if "band2d" in kinds:
        out["band2d"] = measure_band(n, repeats, 2)
    peak = peak_rss()
    count = out.get("particles", n)
    out.update(peak_bytes=peak, peak_bytes_per_particle=peak / count,
               peak_above_start_per_particle=(peak - base_rss) / count)
    return out


COMPILE_SCRIPT = """
import json, time, numpy as np
start = time.perf_counter()
from sphpf.bench import bench_config
from sphpf.discretization.build import discretize
from sphpf.models.kobayashi import KobayashiParams
from sphpf.solvers.sph_pfm import Stepper
imported = time.perf_counter()
disc = discretize(bench_config(400, "{kernel}"))
built = time.perf_counter()
stepper = Stepper(disc.ops, KobayashiParams(), np.zeros(disc.ops.n_domain),
                  np.zeros(disc.ops.n_domain), 1e-6)
stepper.step()
first = time.perf_counter()
stepper.step()
second = time.perf_counter()
print(json.dumps({{"import": imported - start, "build_first": built - imported,
                  "step_first": first - built, "step_again": second - first}}))
"""


def compile_times(kernel: str) -> dict:
    """First-call times in a fresh process with an empty Numba cache (compile included)."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        done = subprocess.run([sys.executable, "-c", COMPILE_SCRIPT.format(kernel=kernel)],
                              env=env, capture_output=True, text=True, check=True)
    times = json.loads(done.stdout.strip().splitlines()[-1])
    times["step_compile"] = times["step_first"] - times["step_again"]
    return times


def refusal_seconds(repeats: int = 3) -> float:
    """The memory guard's refusal of the default disk at spacing 1e-6 (3.5e13 particles by
    its estimate, refused before any particle is made), best of ``repeats`` seconds: what a
    hostile spacing costs, measured here instead of asserted in a test."""
    from sphpf.runner import validate

    config = Config(scene=SeedScene(), geometry=DiskGeometry(),
                    particles=ParticlesConfig(distribution="mesh", spacing=1e-6))
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        try:
            validate(config)
        except ConfigError:
            times.append(time.perf_counter() - start)
        else:
            raise RuntimeError("the disk at spacing 1e-6 was not refused")
    return min(times)


def finish(results: dict, triad: float) -> dict:
    for size in results.values():
        for kind in KINDS:
            if kind in size:
                entry = size[kind]
                entry["triad_bytes_per_second"] = triad
                rate = entry["bytes_per_step"] / entry["seconds_per_step"]
                entry["bandwidth_fraction"] = rate / triad
    return results


def markdown(report: dict) -> str:
    lines = [f"# sphpf benchmark ({report['machine']}, {report['threads']} threads)", "",
             f"Triad bandwidth: {report['triad_bytes_per_second'] / 1e9:.2f} GB/s. Kernel "
             f"{report['kernel']} on lattice particles in the unit "
             f"{'cube' if report.get('geometry') == 'box' else 'square'}.", "",
             "| kind | size | s / step | ns / item-step | node updates / s | pair updates / s | "
             "MB / step | GB/s | of triad |", "|---|---|---|---|---|---|---|---|---|"]
    for size in report["sizes"].values():
        for kind in KINDS:
            if kind in size:
                e = size[kind]
                rate = e["bytes_per_step"] / e["seconds_per_step"]
                nodes = e.get("node_updates_per_second")
                lines.append(
                    f"| {kind} | {e['size']:,} | {e['seconds_per_step']:.4g} | "
                    f"{1e9 * e['seconds_per_step'] / e['size']:.1f} | "
                    f"{'' if nodes is None else f'{nodes:.3g}'} | "
                    f"{e['pair_updates_per_second']:.3g} | {e['bytes_per_step'] / 1e6:.1f} | "
                    f"{rate / 1e9:.3g} | {100 * e['bandwidth_fraction']:.2g} % |")
    bands = [(label, size[k]) for label, size in report["sizes"].items()
             for k in ("band", "band2d") if k in size]
    if bands:
        lines += ["", "Bands (Karma-Rappel, ``sphpf.bench.band``; size: active nodes; a node "
                  "update is one phi substep of one active node, U on the band and the coarse "
                  "heat included):", "",
                  "| size label | kind | active | coefficient nodes | stencil | phi substeps | "
                  "U substeps | domain particles | seed R / box | ns / node update |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for label, size in report["sizes"].items():
            for k in ("band", "band2d"):
                if k in size:
                    e = size[k]
                    lines.append(
                        f"| {label} | {k} | {e['size']:,} | {e['coefficient_nodes']:,} | "
                        f"{e['stencil']} | {e['substeps']} | {e['fine_substeps']} | "
                        f"{e['domain_particles']:,} | {e['radius']:.3g} / {e['length']:g} | "
                        f"{1e9 / e['node_updates_per_second']:.0f} |")
    lines += ["", "| size | particles | neighbours / particle | rows B / particle | build s | "
              "build us / centre | spectrum s | peak MiB | peak KiB / particle (above start) |",
              "|---|---|---|---|---|---|---|---|---|"]
    for label, size in report["sizes"].items():
        if "particles" in size:
            lines.append(
                f"| {label} | {size['particles']:,} | {size['neighbours_per_particle']:.1f} | "
                f"{size['interpolant_bytes_per_particle']:.0f} | {size['build_seconds']:.3g} | "
                f"{1e6 * size['build_seconds_per_centre']:.1f} | "
                f"{size.get('spectrum_seconds', math.nan):.3g} | "
                f"{size['peak_bytes'] / 2**20:.0f} | "
                f"{size['peak_bytes_per_particle'] / 1024:.2f} "
                f"({size['peak_above_start_per_particle'] / 1024:.2f}) |")
    c = report.get("compile")
    if c:
        lines += ["", f"Numba, empty cache: first discretization {c['build_first']:.1f} s, "
                  f"first step {c['step_first']:.1f} s (compile {c['step_compile']:.1f} s); "
                  f"imports {c['import']:.1f} s."]
    if "refusal_seconds" in report:
        lines += ["", f"The memory guard refuses the disk at spacing 1e-6 in "
                  f"{report['refusal_seconds']:.3f} s."]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sphpf.bench", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", default="1e4,1e5", help="particles / cells, e.g. 1e4,1e5,1e6")
    parser.add_argument("--geometry", default="square", choices=sorted(GEOMETRY_KINDS),
                        help="square (2D) or box (the unit cube, 3D)")
    parser.add_argument("--kinds", default=None,
                        help="pf,heat,matrix,fd (default: all the geometry measures)")
    parser.add_argument("--kernel", default="mls_s4", help="interpolant family")
    parser.add_argument("--repeats", type=int, default=5, help="timings per step (best kept)")
    parser.add_argument("--no-spectrum", action="store_true", help="skip the spectrum check")
    parser.add_argument("--no-compile", action="store_true", help="skip the compile timing")
    parser.add_argument("--out", default="outputs/bench", help="where the files go")
    parser.add_argument("--triad-doubles", type=int, default=TRIAD_DOUBLES,
                        help="elements per triad array (default: 3 x 512 MiB)")
    parser.add_argument("--worker", type=float, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    allowed = GEOMETRY_KINDS[args.geometry] + EXTRA_KINDS[args.geometry]
    kinds = [k for k in (args.kinds or ",".join(GEOMETRY_KINDS[args.geometry])).split(",")
             if k]
    if not set(kinds) <= set(allowed):
        parser.error(f"--kinds {','.join(kinds)} is not allowed with --geometry "
                     f"{args.geometry}: {', '.join(allowed)}")
    if args.worker:  # one size in this process: print its JSON
        print(json.dumps(measure_size(int(args.worker), kinds, args.kernel, args.repeats,
                                      not args.no_spectrum, args.geometry)))
        return 0
    triad = triad_bandwidth(args.triad_doubles)
    sizes = {}
    for label in args.sizes.split(","):
        command = [sys.executable, "-m", "sphpf.bench", "--worker", label, "--kinds",
                   ",".join(kinds), "--kernel", args.kernel, "--repeats", str(args.repeats),
                   "--geometry", args.geometry]
        command += ["--no-spectrum"] if args.no_spectrum else []
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            sys.exit(f"sphpf.bench: size {label} failed:\n{done.stderr}")
        sizes[label] = json.loads(done.stdout.strip().splitlines()[-1])
        print(f"size {label}: done", file=sys.stderr)
    report = {"machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} "
                         "cores", "threads": get_num_threads(), "kernel": args.kernel,
              "geometry": args.geometry,
              "triad_bytes_per_second": triad, "sizes": finish(sizes, triad)}
    if not args.no_compile:
        report["compile"] = compile_times(args.kernel)
    report["refusal_seconds"] = refusal_seconds()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "benchmark.json").write_text(json.dumps(report, indent=1))
    (out / "benchmark.md").write_text(markdown(report))
    print(markdown(report))
    return 0
