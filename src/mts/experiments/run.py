"""The experiments users run: a composed config in, its runner's run (mts.experiments.runner), a
float out (for sweepers)."""

from __future__ import annotations

import logging
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from mts.core.conf_files import running_search_path
from mts.core.run_record import RECORD, write_record, write_resolved
from mts.experiments.runner import built_run, checked_run

log = logging.getLogger("mts")


def _recorded_by_hydra(out_dir: Path) -> bool:
    """Whether Hydra wrote this very run's record (.hydra/config.yaml in out_dir)."""
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return False
    hydra = HydraConfig.get()
    output_dir = OmegaConf.select(hydra, "runtime.output_dir", throw_on_missing=False)  # none in a rerun's setup
    return hydra.output_subdir == RECORD and output_dir is not None and Path(output_dir).resolve() == out_dir.resolve()


def _checked_on_start() -> bool:
    """Whether Hydra started this run with the start-of-run check (ValidateOnStart) among its
    callbacks: then the config was validated once, before the run folder existed."""
    from hydra.core.hydra_config import HydraConfig

    from mts.experiments.start import ValidateOnStart

    if not HydraConfig.initialized():
        return False
    callbacks = OmegaConf.select(HydraConfig.get(), "callbacks", default=None) or {}
    started = f"{ValidateOnStart.__module__}.{ValidateOnStart.__qualname__}"
    return any(node.get("_target_") == started for node in callbacks.values())


def run(cfg: DictConfig, out_dir: Path, overrides: list[str] = ()) -> float:
    """Run a composed config into `out_dir`. Started by the command line, it was checked before
    the run folder existed and is read here; started from Python (a test, a notebook, a rerun),
    it is checked here, before any file is written."""
    recorded = _recorded_by_hydra(out_dir)
    if recorded and _checked_on_start():
        root, runner = built_run(cfg)
    else:
        root, runner = checked_run(cfg, running_search_path())
    out_dir.mkdir(parents=True, exist_ok=True)
    if recorded:
        write_resolved(cfg, out_dir)
    else:  # a run started from Python (a test, a notebook, a rerun), or with hydra.output_subdir=null:
        write_record(cfg, list(overrides), out_dir)  # always its own, never an earlier run's record
    log.info("runner %s -> %s", root.runner["_target_"], out_dir)
    return runner.run(root, out_dir)
