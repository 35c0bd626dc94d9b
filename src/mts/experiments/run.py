"""The experiments users run, by task: a composed config in, the task's run, a float out (for
sweepers). Each runner's module is imported only when its task runs."""

from __future__ import annotations

import importlib
import logging
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from mts.config.files import running_search_path
from mts.config.methods import load_methods
from mts.config.record import RECORD, write_record, write_resolved
from mts.config.schema import validate_config

log = logging.getLogger("mts")

RUNNERS = {  # task -> (module, function(RootConfig, out_dir) -> float)
    "baseline": ("mts.experiments.baseline", "run_baseline"),
    "datagen": ("mts.experiments.datagen", "run_datagen"),
    "finetune": ("mts.experiments.finetune", "run_finetune"),
    "series": ("mts.experiments.series", "run_series"),
    "soak": ("mts.experiments.soak", "run_soak"),
    "preview": ("mts.pipeline.scene_preview", "run_preview"),
}


def _recorded_by_hydra(out_dir: Path) -> bool:
    """Whether Hydra wrote this very run's record (.hydra/config.yaml in out_dir)."""
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return False
    hydra = HydraConfig.get()
    output_dir = OmegaConf.select(hydra, "runtime.output_dir", throw_on_missing=False)  # none in a rerun's setup
    return hydra.output_subdir == RECORD and output_dir is not None and Path(output_dir).resolve() == out_dir.resolve()


def run(cfg: DictConfig, out_dir: Path, overrides: list[str] = ()) -> float:
    root = validate_config(cfg)
    load_methods(root, running_search_path())  # checked as the command line checks them, before any file
    out_dir.mkdir(parents=True, exist_ok=True)
    if _recorded_by_hydra(out_dir):
        write_resolved(cfg, out_dir)
    else:  # a run started from Python (a test, a notebook, a rerun), or with hydra.output_subdir=null:
        write_record(cfg, list(overrides), out_dir)  # always its own, never an earlier run's record
    log.info("task %s -> %s", root.task, out_dir)
    if root.task == "paper":  # composes one config per series from the command line's overrides
        from mts.experiments.paper import run_paper

        return run_paper(cfg, out_dir, list(overrides))
    if root.task == "bench":  # composes one config per recipe from the command line's overrides
        from mts.experiments.bench import run_bench

        return run_bench(root, out_dir, list(overrides))
    module, function = RUNNERS[root.task]
    return getattr(importlib.import_module(module), function)(root, out_dir)
