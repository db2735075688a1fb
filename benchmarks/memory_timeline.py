"""Peak resident memory per phase of a particle run (issue 10's memory target).

    python benchmarks/memory_timeline.py bench 1e5 [mls_s4|rbf_ge] [steps] [--warm]
    python benchmarks/memory_timeline.py run <sphpf.run overrides...>

``bench``: the pieces of ``sphpf.bench``'s ``pf`` measurement (lattice in the unit square:
discretize, spectrum check, Stepper, steps). ``run``: ``python -m sphpf.run`` with the given
overrides, in this process. ``--warm``: a 5,000-particle pass first, so that the
base includes the compiled code Numba loads on first calls (a fixed ~130 MiB).

Each phase is a wrapped function. Before it runs the kernel's peak RSS (VmHWM) is reset
(``/proc/self/clear_refs``, value 5), so the peak read after it is the phase's own; a phase's
peak includes its sub-phases'. Printed per phase: the peak and the RSS it leaves, in MiB
above the RSS after imports, and in KiB per domain particle. "Peak per particle" is
(peak RSS - RSS after imports) / n; the total peak RSS is printed too.
"""

from __future__ import annotations

import importlib
import sys
import time
from pathlib import Path

PHASES = [  # module, attribute: the name the caller looks up
    ("sphpf.discretization.build", "discretize"),
    ("sphpf.discretization.build", "particle_set"),
    ("sphpf.discretization.build", "ghost_map"),
    ("sphpf.discretization.build", "interpolants"),
    ("sphpf.approx", "radius_neighbors"),
    ("sphpf.approx", "polynomial_reproduction_error"),
    ("sphpf.approx", "_check"),
    ("sphpf.approx.mls", "_build"),
    ("sphpf.approx.rbf", "_build"),
    ("sphpf.discretization.build", "laplacian_weights"),
    ("sphpf.discretization.build", "refit_oscillating_rows"),
    ("sphpf.discretization.build", "ParticleOperators"),
    ("sphpf.discretization.build", "forward_euler_report"),
    ("sphpf.steppers.particles", "step_bounds"),
    ("sphpf.operators", "folded_laplacian"),
    ("sphpf.stability", "_sparse_spectrum"),
    ("sphpf.stability", "gershgorin_dt"),
    ("sphpf.steppers.particles", "Stepper"),
    ("sphpf.driver.probes", "RayProbe"),
    ("sphpf.driver.probes", "final_contour"),
    ("sphpf.driver.outputs", "dataset"),
    ("sphpf.runner", "save_result"),
]


def _status(field: str) -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field):
            return int(line.split()[1]) * 1024
    raise RuntimeError(field)


def _reset_peak() -> None:
    Path("/proc/self/clear_refs").write_text("5")


class Timeline:
    def __init__(self):
        self.base = _status("VmRSS:")
        self.rows: list[tuple[int, str, int, int, float]] = []
        self.stack: list[int] = []  # peak seen so far in each open phase
        self.peak = self.base
        _reset_peak()

    def wrap(self, name, function):
        def wrapped(*args, **kwargs):
            before = _status("VmHWM:")
            if self.stack:
                self.stack[-1] = max(self.stack[-1], before)
            self.peak = max(self.peak, before)
            self.stack.append(_status("VmRSS:"))
            _reset_peak()
            start = time.perf_counter()
            try:
                return function(*args, **kwargs)
            finally:
                seconds = time.perf_counter() - start
                peak = max(self.stack.pop(), _status("VmHWM:"))
                if self.stack:
                    self.stack[-1] = max(self.stack[-1], peak)
                self.peak = max(self.peak, peak)
                self.rows.append((len(self.stack), name, peak, _status("VmRSS:"), seconds))
                # the enclosing phase keeps counting from here
        return wrapped

    def install(self):
        for module, attr in PHASES:
            mod = importlib.import_module(module)
            if hasattr(mod, attr):
                setattr(mod, attr, self.wrap(attr, getattr(mod, attr)))

    def report(self, n: int) -> str:
        self.peak = max(self.peak, _status("VmHWM:"))
        mib, kib = 2.0**20, 1024.0
        lines = [f"base (after imports) {self.base / mib:.0f} MiB; n = {n:,}",
                 "| phase | peak MiB above base | KiB / particle | RSS after MiB above base | s |",
                 "|---|---|---|---|---|"]
        order = sorted(range(len(self.rows)), key=lambda i: i)
        for i in order:
            depth, name, peak, rss, seconds = self.rows[i]
            lines.append(f"| {'. ' * depth}{name} | {(peak - self.base) / mib:.1f} | "
                         f"{(peak - self.base) / n / kib:.2f} | {(rss - self.base) / mib:.1f} | "
                         f"{seconds:.2f} |")
        lines.append(f"total peak {self.peak / mib:.0f} MiB = {self.peak / n / kib:.2f} KiB / "
                     f"particle; above base {(self.peak - self.base) / mib:.0f} MiB = "
                     f"{(self.peak - self.base) / n / kib:.2f} KiB / particle")
        return "\n".join(lines)


def bench(size: float, kernel: str, steps: int, warm: bool) -> None:
    import numpy as np

    from sphpf import bench as sb
    from sphpf.models.kobayashi import KobayashiParams
    from sphpf.solvers import sph_pfm

    if warm:  # every compiled function loaded, ARPACK too: what is left grows with n
        config = sb.bench_config(5000, kernel)
        disc = sb.discretize(config)
        sb.forward_euler_report(disc.ops.folded_laplacian())
        stepper = sph_pfm.Stepper(disc.ops, KobayashiParams(), np.zeros(disc.ops.n_domain),
                                  np.zeros(disc.ops.n_domain), 1e-6)
        stepper.step()
        del config, disc, stepper
    timeline = Timeline()
    timeline.install()
    sb.Stepper = timeline.wrap("Stepper", sph_pfm.Stepper)
    step_time = timeline.wrap("steps", lambda stepper: [stepper.step() for _ in range(steps)])
    config = sb.bench_config(int(size), kernel)
    if kernel.startswith("rbf"):
        config.kernel.gamma = 0.01
    disc = sb.discretize(config)
    report = sb.forward_euler_report(disc.ops.folded_laplacian())
    x, count = disc.particles.x, disc.ops.n_domain
    r = np.hypot(x[:, 0] - 0.5, x[:, 1] - 0.5)
    stepper = sb.Stepper(disc.ops, KobayashiParams(), 0.5 * (1.0 - np.tanh((r - 0.1) / 0.02)),
                         np.zeros(count), 1e-6)
    step_time(stepper)
    print(f"dt_max {report.dt_max!r}; psi sum {stepper.psi[:count].sum()!r}")
    print(timeline.report(count))


def run(overrides: list[str]) -> None:
    from sphpf import run as sr
    from sphpf.steppers import particles as dendrite  # the full-domain stepper's module

    timeline = Timeline()
    timeline.install()
    count = {}
    original = dendrite.Stepper

    def stepper(ops, *args, **kwargs):
        count["n"] = ops.n_domain
        return original(ops, *args, **kwargs)

    dendrite.Stepper = timeline.wrap("Stepper", stepper)
    sys.argv = ["sphpf.run", *overrides]
    try:
        sr.main()
    except SystemExit:
        pass
    print(timeline.report(count.get("n", 1)))


if __name__ == "__main__":
    if sys.argv[1] == "bench":
        bench(float(sys.argv[2]), sys.argv[3] if len(sys.argv) > 3 else "mls_s4",
              int(sys.argv[4]) if len(sys.argv) > 4 else 20, "--warm" in sys.argv)
    else:
        run(sys.argv[2:])
