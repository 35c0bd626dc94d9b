"""The experiment dispatcher: a validated config in, the task's run, a float out (for sweepers)."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Callable

from omegaconf import DictConfig

from mts.schema import RootConfig, validate_config

log = logging.getLogger("mts")


def _baseline(cfg: RootConfig, out_dir: Path) -> float:
    from mts.experiments.baseline import run_baseline

    return run_baseline(cfg, out_dir)


def _datagen(cfg: RootConfig, out_dir: Path) -> float:
    from mts.experiments.datagen import run_datagen

    return run_datagen(cfg, out_dir)


TASK_RUNNERS: dict[str, Callable[[RootConfig, Path], float]] = {
    "baseline": _baseline,
    "datagen": _datagen,
}


def run(cfg: DictConfig, out_dir: Path) -> float:
    root = validate_config(cfg)
    out_dir.mkdir(parents=True, exist_ok=True)
    log.info("task %s -> %s", root.task, out_dir)
    return TASK_RUNNERS[root.task](root, out_dir)
