"""Hydra entry point: ``python -m sphpf.run [overrides]``. Nothing numerical here.

Bad input ends the run with one line on stderr naming the key and exit code 2 (Hydra's own
composition errors too: unknown keys and options list the choices); a failed numerical
construction (ill-conditioned interpolants, unstable step) with exit code 3; a stop request
with 128 + the signal (130 for Ctrl-C). In a multirun a job's error is re-raised so Hydra
records the job as failed and goes on; the sweep then ends with the first one's line.
Overrides that would make Hydra instantiate a Python object (``_target_``) are refused:
configs name registered variants, never import paths.
"""

from __future__ import annotations

import dataclasses
import os
import re
import signal
import sys
from pathlib import Path

import hydra
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

from sphpf import ConfigError, NumericalError, RunInterrupted, SphpfError
from sphpf.config import (
    GEOMETRY_SCHEMAS,
    MODEL_SCHEMAS,
    Config,
    KernelConfig,
    NarrowBandConfig,
    OutputConfig,
    ParticlesConfig,
    PlotConfig,
    SolverConfig,
)
from sphpf.runner import run
from sphpf.scenes import SCENES

CONF_DIR = Path(__file__).resolve().parents[1] / "conf"


def register_schemas() -> None:
    """Structured-config schemas: Hydra type-checks every key against these."""
    store = ConfigStore.instance()
    store.store(name="base_config", node=Config)
    store.store(group="kernel", name="base_kernel", node=KernelConfig)
    store.store(group="particles", name="base_particles", node=ParticlesConfig)
    store.store(group="output", name="base_output", node=OutputConfig)
    store.store(group="plot", name="base_plot", node=PlotConfig)
    store.store(group="solver", name="base_solver", node=SolverConfig)
    store.store(group="narrow_band", name="base_narrow_band", node=NarrowBandConfig)
    for name, schema in GEOMETRY_SCHEMAS.items():
        store.store(group="geometry", name=f"base_{name}", node=schema)
    for name, schema in MODEL_SCHEMAS.items():
        store.store(group="model", name=f"base_{name}", node=schema)
    for name, scene in SCENES.items():
        store.store(group="scene", name=f"base_{name}", node=scene.schema)


def exit_code(err: SphpfError) -> int:
    """2: bad input; 3: a numerical failure (the result file keeps the last good state);
    128 + the signal when stopped (likewise; 130 for Ctrl-C), as a shell reports it."""
    if isinstance(err, RunInterrupted):
        name = re.search(r"\bby (SIG[A-Z]+)", str(err))
        return 128 + (getattr(signal, name.group(1)) if name else signal.SIGINT)
    return 3 if isinstance(err, NumericalError) else 2


def to_config(cfg: DictConfig) -> Config:
    """Hydra's composed config as the library's dataclasses."""
    try:
        config = OmegaConf.to_object(cfg)
    except Exception as err:  # interpolation or type errors surfaced on resolution
        raise ConfigError(str(err).splitlines()[0]) from err
    if not isinstance(config, Config):
        raise ConfigError("the composed config does not follow the base_config schema")
    return config


def config_groups_help() -> str:
    """``group: option, ...`` for every group of ``conf/`` (its files are the options a user
    picks; the schemas of :func:`register_schemas` are not), for ``--help``."""
    lines = []
    for folder in sorted(p for p in CONF_DIR.rglob("*") if p.is_dir()):
        group = folder.relative_to(CONF_DIR).as_posix()
        options = sorted(p.stem for p in folder.glob("*.yaml"))
        if options and group.split("/")[0] != "hydra":
            lines.append(f"{group}: {', '.join(options)}")
    return "\n".join(lines)


register_schemas()
OmegaConf.register_new_resolver("sphpf_config_groups", config_groups_help, replace=True)
if not CONF_DIR.is_dir():
    sys.exit(f"sphpf: error: config directory {CONF_DIR} not found: install sphpf from its "
             "source tree with `pip install -e .`")


def limit_threads_per_job(hydra_config) -> None:
    """In a parallel sweep on one machine (a launcher with ``n_jobs``, e.g.
    ``hydra/launcher=local``) give each job at most cores / jobs Numba threads, so that jobs x
    threads never exceeds the cores, whatever NUMBA_NUM_THREADS the parent set."""
    import numba

    n_jobs = hydra_config.launcher.get("n_jobs") if "launcher" in hydra_config else None
    if hydra_config.mode != RunMode.MULTIRUN or not isinstance(n_jobs, int):
        return
    cores = os.cpu_count() or 1
    jobs = cores if n_jobs < 0 else min(n_jobs, cores)  # joblib: -1 is one job per core
    numba.set_num_threads(max(1, min(numba.get_num_threads(), cores // max(jobs, 1))))


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="config")
def main(cfg: DictConfig) -> None:
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    (out_dir / "error.txt").unlink(missing_ok=True)  # a rerun's own outcome, not an old one
    limit_threads_per_job(HydraConfig.get())
    try:
        run(to_config(cfg), out_dir)
    except SphpfError as err:
        (out_dir / "error.txt").write_text(f"{type(err).__name__}: {err}\n")
        if HydraConfig.get().mode == RunMode.MULTIRUN:
            if isinstance(err, RunInterrupted):  # Ctrl-C stops the whole sweep
                raise KeyboardInterrupt from err
            raise
        print(f"sphpf: error: {err}", file=sys.stderr)
        sys.exit(exit_code(err))


# Hydra keys that instantiate a Python object from the text they hold.
INSTANTIATING = ("_target_", "_partial_", "_args_", "_recursive_", "_convert_")


def refuse_instantiation(args: list[str]) -> None:
    for arg in args:
        key = arg.split("=", 1)[0].lstrip("+~")
        if any(part in INSTANTIATING for part in key.split(".")):
            raise ConfigError(f"{key} is not allowed: sphpf instantiates nothing from user "
                              "input; configs name registered variants (kernel=mls_s4, ...)")


def _schema_keys(object_type) -> list[str] | None:
    if isinstance(object_type, type) and dataclasses.is_dataclass(object_type):
        return [f.name for f in dataclasses.fields(object_type)]
    return None


def hydra_error_line(err: BaseException) -> str:
    """One line naming the key for an error of Hydra's composition (or OmegaConf's)."""
    from hydra.errors import MissingConfigException, OverrideParseException
    from omegaconf.errors import ConfigAttributeError, ConfigKeyError, OmegaConfBaseException

    cause = err.__cause__ if isinstance(err.__cause__, OmegaConfBaseException) else err
    if isinstance(err, MissingConfigException):
        text = str(err)
        missing = re.search(r"Could not find '([^']+)'", text)
        group, _, option = (missing.group(1) if missing else "?").rpartition("/")
        options = re.findall(r"^\t(\S+)$", text.split("Config search path")[0], re.M)
        options = [o for o in options if not o.startswith("base_")]
        return (f"{group or 'config'} = {option!r} is not allowed: one of {options}"
                if group else f"{text.splitlines()[0]}")
    if isinstance(err, OverrideParseException):
        key = (getattr(err, "override", None) or "?=").split("=", 1)[0].lstrip("+~")
        return f"{key}: the override does not parse ({str(err).splitlines()[0].strip()})"
    key = getattr(cause, "full_key", None)
    message = (getattr(cause, "msg", None) or str(cause)).splitlines()[0]
    if isinstance(cause, (ConfigAttributeError, ConfigKeyError)) and key:
        known = _schema_keys(getattr(cause, "object_type", None))
        parent = key.rpartition(".")[0] or "the config"
        return (f"{key} is not a key: {parent} takes one of {known}" if known
                else f"{key} is not a key ({message})")
    return f"{key} is not allowed: {message}" if key else message


def output_dir_error(err: BaseException) -> str | None:
    """One line naming the key when ``err`` is Hydra failing to create or write a run's
    output directory (``hydra.run.dir``; a sweep's ``hydra.sweep.dir``), else None.

    Hydra makes the directory, opens ``run.log`` in it and saves ``.hydra/`` before sphpf's
    code runs; the frame that failed tells which key named the directory."""
    cause = err if isinstance(err, OSError) else err.__cause__ or err.__context__
    if not isinstance(cause, OSError):
        return None
    key = path = None
    frames, tb = [], err.__traceback__
    while tb is not None:
        frames.append(tb.tb_frame)
        tb = tb.tb_next
    for frame in frames:
        if "hydra" not in frame.f_code.co_filename:
            continue
        names = frame.f_locals
        if frame.f_code.co_name == "run_job" and "job_dir_key" in names:
            key, path = names["job_dir_key"], names.get("output_dir")
        elif "sweep_dir" in names:
            key, path = "hydra.sweep.dir", names["sweep_dir"]
    if key is None:
        return None
    reason = cause.strerror or str(cause)
    return (f"{key} = {str(path or cause.filename)!r} is not allowed: the run's output "
            f"directory cannot be written ({reason}: {cause.filename}); set {key}=<a "
            "writable directory>")


def cli() -> None:
    """``python -m sphpf.run``: Hydra's main with sphpf's one-line errors."""
    try:
        refuse_instantiation(sys.argv[1:])
    except ConfigError as err:
        print(f"sphpf: error: {err}", file=sys.stderr)
        sys.exit(2)
    # Hydra would print its own multi-line report with a partial traceback and exit 1;
    # with HYDRA_FULL_ERROR it re-raises instead and the lines below report (one line).
    os.environ["HYDRA_FULL_ERROR"] = "1"
    try:
        main()
    except SphpfError as err:  # a multirun's failed job, re-raised at the sweep's end
        print(f"sphpf: error: {err}", file=sys.stderr)
        sys.exit(exit_code(err))
    except Exception as err:
        if (line := output_dir_error(err)) is not None:
            print(f"sphpf: error: {line}", file=sys.stderr)
            sys.exit(2)
        from hydra.errors import HydraException
        from omegaconf.errors import OmegaConfBaseException

        if not isinstance(err, (HydraException, OmegaConfBaseException)) or \
                os.environ.get("SPHPF_TRACEBACK") == "1":
            raise
        print(f"sphpf: error: {hydra_error_line(err)}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    cli()
