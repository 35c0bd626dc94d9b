"""The Hydra callback that checks every value before Hydra creates the run or sweep folder, so
bad input writes nothing: the config, its runner's checks and its method files, in one line."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from mts.cli.app import exit_with
from mts.cli.sweep_jobs import SWEEP_JOBS, grid_size, sweep_lines
from mts.core.checks import creatable_dir, require
from mts.core.conf_files import config_folders
from mts.config.schema import ConfigError
from mts.experiments.runner import checked_run


def exit_on_config_error(cfg: DictConfig, output_key: str, where: str = "") -> None:
    """Validate, or report the reason in one line (after `where`) and exit with status 2."""
    try:
        checked_run(cfg, config_folders(cfg))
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
        # How many jobs the sweep holds, as its sweeper takes the overrides: the jobs' CPU share.
        params = config.hydra.sweeper.get("params")
        os.environ[SWEEP_JOBS] = str(grid_size(sweep_lines(params, list(config.hydra.overrides.task))))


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
            exit_on_config_error(loader.load_sweep_config(config, job), "hydra.sweep.dir",
                                 f"sweep job {' '.join(job)}: ")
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
