"""Hydra entry point: ``python -m sphpf.run [overrides]``. Nothing numerical here.

Bad input ends the run with one line on stderr naming the key and exit code 2; a failed
numerical construction (ill-conditioned interpolants, unstable step) with exit code 3.
In a multirun the error is re-raised so Hydra records the job as failed and goes on.
"""

from __future__ import annotations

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
    130: interrupted by the user (likewise), as a shell reports Ctrl-C."""
    if isinstance(err, RunInterrupted):
        return 130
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


register_schemas()
if not CONF_DIR.is_dir():
    sys.exit(f"sphpf: error: config directory {CONF_DIR} not found: install sphpf from its "
             "source tree with `pip install -e .`")


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="config")
def main(cfg: DictConfig) -> None:
    out_dir = Path(HydraConfig.get().runtime.output_dir)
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


if __name__ == "__main__":
    main()
