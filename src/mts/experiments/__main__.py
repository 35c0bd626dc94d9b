"""Command line: `python -m mts.experiments +experiment=NAME [key=value ...]` (also `mts ...`)."""

from __future__ import annotations

import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from mts.allocator import prefer_mimalloc
from mts.config_files import CONF_DIR, available_experiments


def check_experiment_names(argv: list[str]) -> None:
    """Fail in one line, listing what exists, when +experiment= names an unknown experiment."""
    known = available_experiments()
    for arg in argv:
        key, _, value = arg.partition("=")
        if key.lstrip("+~") != "experiment" or not value:
            continue
        for name in value.split(","):
            if name not in known:
                print(f"mts: unknown experiment '{name}'; available: {', '.join(known)}", file=sys.stderr)
                sys.exit(2)


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="config")
def hydra_entry(cfg: DictConfig) -> float:
    from mts.experiments.app import run_job

    hydra_cfg = HydraConfig.get()
    return run_job(cfg, Path(hydra_cfg.runtime.output_dir), list(hydra_cfg.overrides.task),
                   multirun=hydra_cfg.mode == RunMode.MULTIRUN)


def main() -> None:
    check_experiment_names(sys.argv[1:])
    prefer_mimalloc()
    hydra_entry()


if __name__ == "__main__":
    main()
