"""Hydra callbacks that gather a sweep's jobs (the validation before anything is written:
mts.experiments.start)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Callable

from hydra.experimental.callback import Callback
from omegaconf import DictConfig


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
