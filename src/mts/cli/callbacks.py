"""Hydra callbacks: validation before anything is written, and gathering a sweep's jobs."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Callable

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from mts.cli.app import exit_with
from mts.config.checks import creatable_dir, require
from mts.config.files import config_folders
from mts.config.methods import load_methods
from mts.config.schema import ConfigError, validate_config


def exit_on_config_error(cfg: DictConfig, output_key: str, where: str = "") -> None:
    """Validate, or report the reason in one line (after `where`) and exit with status 2."""
    try:
        root = validate_config(cfg)
        folders = config_folders(cfg)
        load_methods(root, folders)
        if root.task == "bench":  # the methods it times
            load_methods(root, folders, "bench.methods")
        folder = OmegaConf.select(cfg, output_key)
        require(creatable_dir(Path(folder)), output_key, folder, "must be a writable folder (or creatable inside one)")
    except ConfigError as err:
        exit_with(ConfigError(f"{where}{err}") if where else err)


class ValidateOnStart(Callback):
    """Runs before Hydra creates the output folder, so a bad value leaves nothing behind."""

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        exit_on_config_error(config, "hydra.run.dir")

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        exit_on_config_error(config, "hydra.sweep.dir")
        check_sweep_jobs(config)
        check_launcher(config.hydra.launcher)


def check_sweep_jobs(config: DictConfig) -> None:
    """Every job's config checked as the sweeper will compose it, before the sweep folder exists:
    the master config holds none of the swept values, so a bad one (model.input_size=128,5000)
    would fail only when its job ran, after the jobs before it. A grid's every job is checked (a
    value at a time beyond mts.cli.sweep_jobs.MAX_JOBS_CHECKED_TOGETHER jobs); an interval the
    sweeper draws from is checked at both ends."""
    from hydra.core.global_hydra import GlobalHydra
    from hydra.errors import HydraException

    from mts.cli.app import _one_line
    from mts.cli.sweep_jobs import sweep_jobs

    loader = GlobalHydra.instance().config_loader()
    try:
        for job in sweep_jobs(config, loader):
            exit_on_config_error(loader.load_sweep_config(config, job), "hydra.sweep.dir", f"sweep job {' '.join(job)}: ")
    except HydraException as err:
        exit_with(ConfigError(_one_line(err)))


def check_launcher(node: DictConfig) -> None:
    """A launcher class may check its own node (`check_node`), here before the sweep folder exists."""
    from hydra.utils import get_class

    check = getattr(get_class(str(node._target_)), "check_node", None)
    if check is not None:
        try:
            check(node)
        except ConfigError as err:
            exit_with(err)


def report_failure(callback: Callback, gather: Callable[[], object]) -> None:
    """Run an end-of-sweep step; a failure is one `mts:` line instead of Hydra's warning with a
    traceback (the jobs' own outputs are complete either way)."""
    try:
        gather()
    except Exception as err:  # noqa: BLE001 - any failure of the step is reported, none hidden
        print(f"mts: {type(callback).__name__} could not gather the sweep: {type(err).__name__}: {err}",
              file=sys.stderr)


class Table2Writer(Callback):
    """At the end of a fine-tuning sweep, gather every job into table2.csv/.md and a plot."""

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        from mts.analysis.table2 import write_table2

        report_failure(self, lambda: write_table2(Path(config.hydra.sweep.dir)))


class SweepWriter(Callback):
    """At the end of every multirun, gather its jobs into sweep.csv/.md and a figure of `metrics`
    (dotted keys of the jobs' figures) against the swept key `x` (the first swept key if null)."""

    def __init__(self, metrics: list[str] | None = None, x: str | None = None, title: str = "Sweep") -> None:
        self.metrics, self.x, self.title = list(metrics or []), x, title

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        from mts.analysis.sweep import write_sweep

        report_failure(self, lambda: write_sweep(Path(config.hydra.sweep.dir), self.metrics, self.x, self.title))
