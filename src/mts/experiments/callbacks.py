"""Hydra callbacks of the experiments."""

from __future__ import annotations

import sys
from typing import Any, NoReturn

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from mts.schema import ConfigError, validate_config


def exit_with_config_error(err: ConfigError) -> NoReturn:
    """The one-line report of a bad value, and exit status 2."""
    print(f"mts: config error: {err}", file=sys.stderr)
    # SystemExit passes through Hydra's callback guard (it only catches Exception).
    sys.exit(2)


def exit_on_config_error(cfg: DictConfig) -> None:
    """Validate, or report the reason in one line and exit with status 2."""
    try:
        validate_config(cfg)
    except ConfigError as err:
        exit_with_config_error(err)


class ValidateOnStart(Callback):
    """Runs before Hydra creates the output folder, so a bad value leaves nothing behind."""

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        exit_on_config_error(config)

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        exit_on_config_error(config)


class Table2Writer(Callback):
    """At the end of a fine-tuning sweep, gather every job into table2.csv/.md and a plot."""

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        from pathlib import Path

        from mts.analysis.table2 import write_table2

        write_table2(Path(config.hydra.sweep.dir))
