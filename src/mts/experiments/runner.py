"""An experiment's runner: the class its file names under `runner._target_` (conf/runner/).

A runner is built once per run from the recorded config, checks what spans the config's groups
for its kind of run before any work (`check`), and runs (`run`): the validated config and the
run folder in, a float out (the objective a sweeper optimises). The run folder holds the run's
record (`.hydra/`) when `run` is called, so a runner that composes sub-runs (the paper's series,
the bench's recipes) reads the command line's overrides from there. A user's kind of experiment
is a subclass in their own module, named by its dotted path (docs/extending.md).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from mts.config.checks import ConfigError, importable, require
from mts.config.methods import load_methods
from mts.config.record import read_record
from mts.config.schema import RootConfig, validate_config


class Runner:
    """The base of every runner. `makes_data`: the run builds (or reuses) the training data, so
    the config's training-data checks apply (RootConfig.check_training_data)."""

    makes_data = False

    def check(self, cfg: RootConfig, folders: list[Path]) -> None:
        """Refuse, in one line and before any work, a config this run cannot carry out;
        `folders` is the run's config search path."""
        if self.makes_data:
            cfg.check_training_data()

    def run(self, cfg: RootConfig, out_dir: Path) -> float:
        raise NotImplementedError


def build_runner(node: dict[str, Any]) -> Runner:
    """The runner a `runner` node names, built with the node's other keys."""
    cls = importable(node["_target_"], "runner._target_")
    require(isinstance(cls, type) and issubclass(cls, Runner), "runner._target_", node["_target_"],
            "must name a runner class (a subclass of mts.experiments.runner.Runner)")
    try:
        return cls(**{k: v for k, v in node.items() if k != "_target_"})
    except TypeError as err:
        raise ConfigError(f"runner={node!r} is invalid: {err}") from None


def recorded_overrides(out_dir: Path) -> list[str]:
    """The command line's overrides of the run recorded in `out_dir`."""
    return read_record(out_dir)[1]


def checked_run(cfg: DictConfig, folders: list[Path]) -> tuple[RootConfig, Runner]:
    """The composed config validated, its runner built and its own checks passed, and its
    methods loaded (read_method checks each), with the config search path `folders`: every
    check that needs no work done, in one line for the first that fails."""
    root = validate_config(cfg)
    runner = build_runner(root.runner)
    runner.check(root, folders)
    load_methods(root)
    return root, runner
