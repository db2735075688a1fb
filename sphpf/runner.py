"""Run one configuration: validate (generic keys, then the scene's), skip it if its result is
complete already, resume it from a checkpoint if asked, run its scene, write ``result.nc``.
No Hydra here."""

from __future__ import annotations

import logging
import platform
import time
import zipfile
from pathlib import Path

import yaml
from numba.core import event
from threadpoolctl import threadpool_limits

from sphpf import ConfigError, NumericalError, RunInterrupted, __version__, precompile
from sphpf.config import Config, fail, validate_generic
from sphpf.geometry import dimension
from sphpf.identity import config_hash, differing_keys, to_yaml
from sphpf.io import Checkpoints, checkpoint_attrs, checkpoints, load_checkpoint, read_attrs, save
from sphpf.scenes import SCENES

log = logging.getLogger(__name__)

RESULT_NAME = "result.nc"


def validate(config: Config) -> Config:
    """Every check a run makes before building anything: the generic keys
    (:func:`sphpf.config.validate_generic`), then the scene's own (which builds the domain,
    if it has one, to check the spacing against it). Raises :class:`sphpf.ConfigError`
    naming the key."""
    name = getattr(config.scene, "name", config.scene)
    if name not in SCENES:
        fail("scene", name, f"one of {sorted(SCENES)}")
    scene = SCENES[name]
    # the scene's dimensions first: a 3D geometry for a 2D scene is the refusal to name,
    # before keys that only a 3D run reads (solver.laplacian: 7 or 19 on a 3D grid)
    dim = dimension(getattr(config.geometry, "name", None) or "square")
    if dim == 3 and dim not in scene.dims:  # one line, before the scene builds anything
        fail("geometry", config.geometry.name, f"it is 3D, and scene={name} runs in "
             f"{' and '.join(f'{d}D' for d in scene.dims)} only (3D scenes: "
             f"{', '.join(sorted(n for n, s in SCENES.items() if 3 in s.dims))}; the 3D phase "
             "field runs in scene=kr_steady_tip, on the FD grid, on lattice particles or on the 3D "
             "band, and in scene=seed, on the FD grid)")
    validate_generic(config, scene.needs)
    scene.validate(config)
    return config


def run_dimension(config: Config, scene) -> int:
    """The run's dimension: its geometry's, or the scene's one (``diffusion_1d``)."""
    dim = dimension(config.geometry.name)
    return dim if dim in scene.dims else scene.dims[0]


def complete(path: Path, digest: str) -> bool:
    """Whether ``path`` is a finished result of the config hashed ``digest``."""
    attrs = read_attrs(path) if path.exists() else None
    return bool(attrs) and attrs.get("status") == "completed" and \
        attrs.get("config_hash") == digest


def _readable(path: Path) -> tuple[dict, dict] | None:
    """A checkpoint's arrays and attributes, or None with a warning naming it when it cannot
    be read (a damaged file: truncated, overwritten, not a checkpoint)."""
    try:
        return load_checkpoint(path)
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as err:
        log.warning("checkpoint %s is damaged (%s: %s): passed over for an older one", path,
                    type(err).__name__, err)
        return None


def resume_state(config: Config, out_dir: Path, digest: str) -> tuple[dict, dict] | None:
    """The newest checkpoint of this config: in ``out_dir`` (whose checkpoints of another
    config are refused, naming the differing keys), else in its sibling run directories (a
    rerun of the default dated ``outputs/<scene>/<date>`` lands in a new one). A damaged
    checkpoint is named in a warning and the next older one is used."""
    own = checkpoints(out_dir)[::-1]
    others = []  # readable checkpoints of another config, newest first
    for path in own:
        attrs = checkpoint_attrs(path)
        if attrs is None:
            log.warning("checkpoint %s is damaged (its attributes cannot be read): passed "
                        "over for an older one", path)
        elif attrs.get("config_hash") != digest:
            others.append((path, attrs))
        elif (state := _readable(path)) is not None:
            return state
    if others:
        path, attrs = others[0]
        keys = differing_keys(config, yaml.safe_load(attrs.get("config", "{}")) or {})
        raise ConfigError(f"resume = True is not allowed: the checkpoint {path} is of "
                          f"another config (differing keys: {', '.join(keys) or 'unknown'})")
    found = []
    if out_dir.parent.is_dir():
        for sibling in out_dir.parent.iterdir():
            for path in checkpoints(sibling) if sibling.is_dir() else ():
                attrs = checkpoint_attrs(path)
                if attrs is None:
                    log.warning("checkpoint %s is damaged (its attributes cannot be read): "
                                "passed over", path)
                elif attrs.get("config_hash") == digest:
                    found.append((attrs["step"], path.stat().st_mtime, path))
    for _, _, path in sorted(found, reverse=True):  # newest first; a damaged one is skipped
        state = _readable(path)
        if state is not None:
            return state
    log.info("resume = true: no checkpoint of this config; starting at step 0")
    return None


def environment() -> dict:
    """What a bit-identical rerun needs to match: package versions, threads, CPU."""
    import netCDF4
    import numba
    import numpy
    import scipy
    import xarray

    cpu = platform.processor()
    try:
        with open("/proc/cpuinfo") as handle:
            cpu = next((line.split(":", 1)[1].strip() for line in handle
                        if line.startswith("model name")), cpu)
    except OSError:
        pass
    return {"python_version": platform.python_version(), "numpy_version": numpy.__version__,
            "numba_version": numba.__version__, "scipy_version": scipy.__version__,
            "xarray_version": xarray.__version__, "netcdf4_version": netCDF4.__version__,
            "numba_threads": int(numba.get_num_threads()), "cpu_model": cpu or "unknown",
            "platform": platform.platform()}


def run(config: Config, out_dir: str | Path) -> Path:
    """Run ``config`` and write its result file into ``out_dir``; return the file's path.

    A ``result.nc`` already complete for the same config hash is kept and the run skipped
    (this is what lets a rerun sweep skip its finished members). A scene with a time loop
    checkpoints it into ``out_dir``; ``config.resume`` continues from the newest checkpoint
    of the same config (:func:`resume_state`).

    Raises :class:`sphpf.ConfigError` for bad input and :class:`sphpf.NumericalError`
    when a numerical construction fails, both before any long computation where possible.
    """
    validate(config)
    out_dir = Path(out_dir)
    scene = SCENES[config.scene.name]
    digest = config_hash(config)
    result_path = out_dir / RESULT_NAME
    if complete(result_path, digest):
        log.info("%s is complete for this config (hash %s): skipped", result_path, digest)
        return result_path
    if config.resume and not scene.resumable:  # silently starting over would lose the state
        raise ConfigError(f"resume = True is not allowed: scene {config.scene.name} writes no "
                          "checkpoints (its runs start from step 0)")
    kwargs = {}
    if scene.resumable:
        resume = resume_state(config, out_dir, digest) if config.resume else None
        if resume is None:
            for stale in checkpoints(out_dir):  # a fresh start: older states are not ours
                stale.unlink()
        kwargs["checkpoints"] = Checkpoints(
            out_dir, config.output.checkpoint_every,
            {"config_hash": digest, "config": to_yaml(config)}, resume)
    dim = run_dimension(config, scene)
    log.info("scene %s in %dD (builds: %s), kernel %s", config.scene.name, dim,
             ", ".join(scene.needs), config.kernel.family)
    # Numba fires "numba:compile" around each compilation of a kernel for a signature its
    # cache does not hold (loading from the cache fires none); a kernel's compilation
    # compiles the kernels it calls inside its own, so the timer adds up the outermost
    # events only: the seconds of the run spent compiling (0 with a warm cache), a part of
    # wall_seconds and of the build / spectrum / loop seconds where it happened.
    compile_clock = event.TimingListener()
    start, cpu_start = time.perf_counter(), time.process_time()
    # one BLAS thread while the scene runs: Numba's threads hold the cores, and OpenBLAS
    # threads that spin after a numpy dot or matmul between two parallel kernels take a
    # core from them (the band run's per-step dot over 10,000+ nodes: 27 s against 12 s)
    # on a cold Numba cache, a second process compiles the default job's kernels from the
    # loop's end while this one compiles from the build's start (sphpf.precompile)
    worker = precompile.start()
    try:
        with threadpool_limits(limits=1, user_api="blas"), \
                event.install_listener("numba:compile", compile_clock):
            dataset = scene.run(config, **kwargs)
    finally:
        precompile.stop(worker)
    wall = time.perf_counter() - start
    # the process's CPU seconds (all its threads): on a machine other work shares, the cost
    # of a one-thread run that its wall time, stretched by the others, is not
    cpu = time.process_time() - cpu_start
    dataset.attrs.setdefault("status", "completed")  # scenes without a loop finish or raise
    dataset.attrs.update(
        {
            "title": f"sphpf {config.scene.name} run",
            "Conventions": "CF-1.8",
            "sphpf_version": __version__,
            "scene": config.scene.name,
            "scene_needs": ", ".join(scene.needs),
            "dimension": dim,
            "kernel": config.kernel.family,
            "wall_seconds": wall,
            "compile_seconds": compile_clock.duration if compile_clock.done else 0.0,
            "cpu_seconds": cpu,
            "config": to_yaml(config),
            "config_hash": digest,
            **environment(),
        }
    )
    if "checkpoints" in kwargs:
        state = kwargs["checkpoints"]
        dataset.attrs.update({
            "checkpoint_seconds": state.seconds, "checkpoints_written": state.written,
            "resumed_from_step": int(state.resume[1]["step"]) if state.resume else -1})
    path = save(dataset, result_path)
    log.info("wrote %s (%.2f s)", path, wall)
    if scene.plot is not None:
        for figure in scene.plot(config, path):
            log.info("wrote %s", figure)
    status = dataset.attrs.get("status", "completed")
    if status == "completed" and "checkpoints" in kwargs:
        kwargs["checkpoints"].clear()  # the result holds everything they held
    if status.startswith("interrupted"):
        raise RunInterrupted(f"{status} ({path})")
    if status != "completed":  # e.g. a blow-up: the file holds the last good state
        raise NumericalError(f"{status} ({path})")
    return path
