"""The root config schema and its validation.

Hydra composes the YAML under `mts/conf/`; `validate_config` then merges the result onto these
dataclasses (wrong types and unknown keys fail there) and checks every range. Every failure is
a single-line `ConfigError` naming the full key, raised before any simulation or file writing.
Values live in the YAML files only (the schemas have no defaults), so there is one source.
The schemas are not registered in Hydra's ConfigStore on purpose: Hydra reports its own
compose-time errors over several lines, and we want one line for every bad value. The Trainer,
its callbacks and loggers are free-form `_target_` nodes (the flags the training rests on are
checked here, every key against its class before the training's data is made:
mts.pipeline.training). No module here imports torch.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

from omegaconf import DictConfig, OmegaConf, open_dict, read_write
from omegaconf.errors import OmegaConfBaseException

from mts.core.checks import ConfigError, Each, Holds, NamesClass, check_fields, require
from mts.core.conf_files import available_options, config_folders
from mts.config.learning import (TRAINER_MIRRORS, BenchConfig, DatasetConfig, EvaluationConfig, ModelConfig,
                                 PathsConfig, SoakConfig, TrainConfig)
from mts.config.world import CameraConfig, ControllerConfig, RendererConfig, SegmentationConfig, TrialsConfig

__all__ = ["ConfigError", "RootConfig", "validate_config", "CameraConfig", "ControllerConfig", "RendererConfig",
           "SegmentationConfig", "TrialsConfig", "BenchConfig", "DatasetConfig",
           "EvaluationConfig", "ModelConfig", "PathsConfig", "SoakConfig", "TrainConfig"]


@dataclass
class RootConfig:
    runner: Annotated[dict[str, Any], NamesClass()]  # the experiment's runner, built by mts.experiments.runner
    scene: Annotated[Any, NamesClass()]  # built as its scene class by mts.pipeline.components
    camera: CameraConfig
    renderer: RendererConfig
    segmentation: SegmentationConfig
    controller: ControllerConfig
    trials: TrialsConfig
    dataset: DatasetConfig
    model: ModelConfig
    train: TrainConfig
    trainer: Annotated[dict[str, Any], NamesClass()]  # lightning.pytorch.Trainer arguments
    callbacks: Annotated[dict[str, Any], Each(NamesClass())]  # name -> Lightning callback node
    # name -> Lightning logger node; the csv one feeds Fig. 3, metrics.json and resumes
    logger: Annotated[dict[str, Any], Each(NamesClass()), Holds("csv")]
    evaluation: EvaluationConfig
    bench: BenchConfig
    soak: SoakConfig
    executor: Annotated[Any, NamesClass()]  # built as its executor class by mts.pipeline.components
    robot: Annotated[Any, NamesClass()]  # what carries the camera, built by mts.pipeline.components
    method: dict[str, Any]  # name -> method node (conf/method/), checked by mts.config.methods when named
    paths: PathsConfig
    progress: bool  # progress bars on stderr
    paper_series: list[str]  # for runner=paper: the experiment files of the series to run

    def check(self, config_dirs: tuple[Path, ...] = ()) -> None:
        """Every group's values (check_fields); the config files bench names among those of the
        shipped configs and `config_dirs` (the run's --config-dir and hydra.searchpath)."""
        check_fields(self, "")
        for name, group in (("recipes", "recipe"), ("scenes", "scene"), ("robots", "robot"), ("executors", "executor")):
            known = available_options(group, config_dirs)
            for option in getattr(self.bench, name):
                require(option in known, f"bench.{name}", option, f"must name {group} files among {', '.join(known)}")
        self.check_trainer()

    def check_trainer(self) -> None:
        """The Trainer flags the training's own checks and files rest on. Its epochs and batch
        limits are `train`'s (TRAINER_MIRRORS: checked against the data there, and read by the lr
        schedule and the reports); and one validation ends every epoch, as metrics.csv, Fig. 3,
        best.ckpt and the resume from the epoch's last.ckpt expect (without one the training
        would fail after its last epoch)."""
        for flag, key in TRAINER_MIRRORS.items():
            own = getattr(self.train, key)
            require(self.trainer.get(flag) == own, f"trainer.{flag}", self.trainer.get(flag),
                    f"must be train.{key} ({own}): set train.{key} instead")
        for flag, once in (("val_check_interval", 1.0), ("check_val_every_n_epoch", 1)):
            value = self.trainer.get(flag, once)
            require(value is not None and value == once, f"trainer.{flag}", value,
                    f"must be {once}: one validation at the end of every epoch (metrics.csv, best.ckpt "
                    "and the resume need it)")

    def within_candidates(self, value: int, key: str) -> None:
        """A count of fresh eligible scenes (soak episodes, bench trials) within trials.max_candidates."""
        require(value <= self.trials.max_candidates, key, value,
                f"must be <= trials.max_candidates={self.trials.max_candidates} (each is a candidate seed)")

    def check_training_data(self) -> None:
        """For a run that makes the training data (unless a given dataset or checkpoint stands in
        for it): its trajectories fit the step cap and the candidate seeds, and its splits give
        the training whole batches."""
        if self.train.dataset_dir or self.evaluation.checkpoint:
            return
        need = self.dataset.shortest_trajectory()
        require(need <= self.controller.max_steps + 1, "controller.max_steps", self.controller.max_steps,
                f"must allow the {need} recorded steps that dataset's sampling rule draws from (>= {need - 1})")
        self.within_candidates(self.dataset.n_trajectories, "dataset.n_trajectories")
        self.train.check_batches(*self.dataset.fewest_split_sizes(), self.model.input_size,
                                 exact=not self.dataset.beyond_best_view)  # those views add samples


def validate_config(cfg: DictConfig | dict) -> RootConfig:
    """Type-check and range-check a composed config; return it as typed dataclasses."""
    root = read_config(cfg)
    root.check(tuple(config_folders(cfg)))
    return root


def read_config(cfg: DictConfig | dict) -> RootConfig:
    """A config as typed dataclasses, without the range checks: for a process that builds from a
    record the run validated (a trial, data or training worker). Its `_target_` nodes stay nodes
    (mts.pipeline.components builds them)."""
    raw = OmegaConf.create(cfg) if isinstance(cfg, dict) else cfg.copy()
    if "hydra" in raw:
        with read_write(raw), open_dict(raw):
            del raw["hydra"]
    try:
        return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(RootConfig), raw))  # type: ignore[return-value]
    except OmegaConfBaseException as err:
        key = getattr(err, "full_key", None) or "config"
        message = str(getattr(err, "msg", err)).splitlines()[0]
        raise ConfigError(f"{key}: {message}") from None
