"""The experiment dispatcher: a validated config in, the task's run, a float out (for sweepers)."""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path
from typing import Callable

from omegaconf import DictConfig

from mts.experiments.outputs import write_text
from mts.schema import ConfigError, RootConfig, validate_config

log = logging.getLogger("mts")


def _baseline(cfg: RootConfig, out_dir: Path) -> float:
    from mts.experiments.baseline import run_baseline

    return run_baseline(cfg, out_dir)


def _datagen(cfg: RootConfig, out_dir: Path) -> float:
    from mts.experiments.datagen import run_datagen

    return run_datagen(cfg, out_dir)


def _finetune(cfg: RootConfig, out_dir: Path) -> float:
    from mts.experiments.finetune import run_finetune

    return run_finetune(cfg, out_dir)


def _series(cfg: RootConfig, out_dir: Path) -> float:
    from mts.experiments.series import run_series

    return run_series(cfg, out_dir)


def _bench(cfg: RootConfig, out_dir: Path) -> float:
    from mts.experiments.bench import run_bench

    return run_bench(cfg, out_dir)


TASK_RUNNERS: dict[str, Callable[[RootConfig, Path], float]] = {
    "baseline": _baseline,
    "datagen": _datagen,
    "finetune": _finetune,
    "series": _series,
    "bench": _bench,
}


def run_job(cfg: DictConfig, out_dir: Path, overrides: list[str], multirun: bool) -> float:
    """Run one Hydra job and record its outcome in `result.json`.

    A bad value ends a single run with one line and exit status 2. In a sweep, a failed job is
    recorded as failed and returns NaN (which sweepers treat as a failed trial), so the other
    jobs and their results carry on.
    """
    try:
        objective = run(cfg, out_dir, overrides)
    except ConfigError as err:
        if not multirun:
            from mts.experiments.callbacks import exit_with_config_error

            exit_with_config_error(err)
        return _record(out_dir, overrides, "failed", error=f"config error: {err}")
    except Exception as err:  # noqa: BLE001 - a sweep records any failure and goes on
        if not multirun:
            raise
        log.exception("job failed: %s", " ".join(overrides))
        return _record(out_dir, overrides, "failed", error=f"{type(err).__name__}: {err}")
    return _record(out_dir, overrides, "ok", objective=objective)


def _record(out_dir: Path, overrides: list[str], status: str, objective: float = math.nan,
            error: str | None = None) -> float:
    out_dir.mkdir(parents=True, exist_ok=True)
    result = {"status": status, "objective": None if math.isnan(objective) else objective,
              "overrides": overrides, "error": error}
    write_text(json.dumps(result, indent=2) + "\n", out_dir / "result.json")
    return objective


def run(cfg: DictConfig, out_dir: Path, overrides: list[str] = ()) -> float:
    root = validate_config(cfg)
    out_dir.mkdir(parents=True, exist_ok=True)
    log.info("task %s -> %s", root.task, out_dir)
    if root.task == "paper":  # composes one config per series, so it needs the raw config
        from mts.experiments.paper import run_paper

        return run_paper(cfg, out_dir, list(overrides))
    return TASK_RUNNERS[root.task](root, out_dir)
