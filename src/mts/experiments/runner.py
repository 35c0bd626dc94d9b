"""An experiment's runner: the class its file names under `runner._target_` (conf/runner/).

A runner is built once per run from the recorded config, checks what spans the config's groups
for its kind of run before any work (`check`), and runs (`run`): the validated config and the
run folder in, a float out (the objective a sweeper optimises). The run folder holds the run's
record (`.hydra/`) when `run` is called, so a runner that composes sub-runs (the paper's series,
the bench's recipes) reads the command line's overrides from there. A user's kind of experiment
is a subclass in their own module, named by its dotted path (docs/extending.md).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from mts.core.checks import ConfigError, require
from mts.core.components import importable
from mts.pipeline.components import built, validated
from mts.pipeline.method_files import load_methods
from mts.core.run_record import read_record
from mts.config.schema import RootConfig, read_config
from mts.config.setting import Setting, data_setting, evaluation_setting


log = logging.getLogger("mts")
SIGHT_SEEDS = 3  # the first scenes of a setting whose target must be in sight from the start


class Runner:
    """The base of every runner. `makes_data`: the run builds (or reuses) the training data, so
    the config's training-data checks apply (RootConfig.check_training_data)."""

    makes_data = False

    def check(self, cfg: RootConfig, folders: list[Path]) -> None:
        """Refuse, in one line and before any work, a config this run cannot carry out;
        `folders` is the run's config search path."""
        if self.makes_data:
            cfg.check_training_data()
            if not (cfg.train.dataset_dir or cfg.evaluation.checkpoint):
                check_in_sight(data_setting(cfg), cfg.dataset.seed, "dataset.scene" if cfg.dataset.scene else "scene",
                               warn=not shares_data_setting(cfg))  # else the evaluation's check warns

    def run(self, cfg: RootConfig, out_dir: Path) -> float:
        raise NotImplementedError


def warn_if_other_fruit(setting: Setting, key: str) -> None:
    """A scene with other red fruit in view and a target rule that takes the largest red region
    servos toward whichever fruit looks biggest: one warning line."""
    if getattr(setting.scene, "shows_other_fruit", lambda: False)() and not setting.segmentation.target.follows_target:
        log.warning("mts: warning: %s=%s shows other fruit beside the target, and the segmentation's target rule "
                    "takes the largest red region; segmentation=hsv_red_tracked follows the target", key,
                    setting.scene._target_)


def shares_data_setting(cfg: RootConfig) -> bool:
    """Whether the evaluation draws and segments where the data does (neither names its own), so
    that a warning about the one is a warning about the other."""
    return all(getattr(cfg, stage).scene is None and getattr(cfg, stage).segmentation is None
               for stage in ("dataset", "evaluation"))


def check_in_sight(setting: Setting, first_seed: int, key: str, warn: bool = True) -> None:
    """A scene whose target is out of sight from its start even without its occluders (a body
    between them, a start that looks away) gives no eligible trial: refused at once instead of
    after every candidate seed. It holds for a scene when any of its first SIGHT_SEEDS does.
    `warn`: also warn (one line) of other fruit the target rule does not tell apart."""
    from mts.sim.scenarios import scene_for_seed

    if warn:
        warn_if_other_fruit(setting, key)
    for seed in range(first_seed, first_seed + SIGHT_SEEDS):
        with scene_for_seed(setting, seed) as scene:
            if scene.fruit_pixels(scene.layout.start, with_leaf=False) > 0:
                return
    raise ConfigError(f"{key}={setting.scene._target_!r} is invalid: its target is out of sight from the start "
                      f"of seeds {first_seed}-{first_seed + SIGHT_SEEDS - 1} even without the occluders (a body "
                      "between the start and the fruit, or a start looking away), so no trial is eligible")


def check_evaluated_trials(cfg: RootConfig) -> None:
    """For a run that evaluates evaluation.methods on trials: their seeds off the training data's,
    their scene's target in sight from the start."""
    check_trial_seeds(cfg, list(cfg.evaluation.methods))
    check_in_sight(evaluation_setting(cfg), cfg.trials.seed, "evaluation.scene" if cfg.evaluation.scene else "scene")


def check_trial_seeds(cfg: RootConfig, names: list[str]) -> None:
    """Where a method of `names` is trained by this run on data it makes, the evaluation's
    candidate seeds must not reach the data's: refused here, not after the training."""
    trained_here = [name for name in names if name in cfg.method and cfg.method[name].get("recipe") == "run"
                    and cfg.method[name].get("checkpoint") is None]
    if not trained_here or cfg.evaluation.checkpoint or cfg.train.dataset_dir:
        return
    span = cfg.trials.max_candidates
    first, data = cfg.trials.seed, cfg.dataset.seed
    require(first + span <= data or data + span <= first, "trials.seed", first,
            f"its candidate seeds [{first}, {first + span}) reach the training data's [{data}, {data + span}) "
            f"(dataset.seed, trials.max_candidates), which {trained_here[0]} trains on; move trials.seed")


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


def built_run(cfg: DictConfig) -> tuple[RootConfig, Runner]:
    """The config and its runner, read from what the start-of-run check validated (checked_run)."""
    root = built(read_config(cfg))
    return root, build_runner(root.runner)


def checked_run(cfg: DictConfig, folders: list[Path]) -> tuple[RootConfig, Runner]:
    """The composed config validated, its runner built and its own checks passed, and its
    methods loaded (read_method checks each), with the config search path `folders`: every
    check that needs no work done, in one line for the first that fails."""
    root = validated(cfg)
    runner = build_runner(root.runner)
    runner.check(root, folders)
    load_methods(root)
    return root, runner
