"""Structured schemas of the config groups, and their validation.

Hydra composes the YAML under `conf/`; `validate_config` then merges the result onto these
dataclasses (wrong types and unknown keys fail there) and checks every range. Every failure is
a single-line `ConfigError` naming the full key, raised before any simulation or file writing.
Values live in the YAML files only (the schemas have no defaults), so there is one source.
The schemas are not registered in Hydra's ConfigStore on purpose: Hydra reports its own
compose-time errors over several lines, and we want one line for every bad value.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf, open_dict, read_write
from omegaconf.errors import OmegaConfBaseException


class ConfigError(ValueError):
    """A config value is of the wrong type, unknown, or outside its allowed range."""


def _require(ok: bool, key: str, value: Any, rule: str) -> None:
    if not ok:
        raise ConfigError(f"{key}={value!r} is invalid: {rule}")


def _positive(value: float, key: str) -> None:
    _require(value > 0, key, value, "must be > 0")


def _vector(value: list[float], key: str, length: int = 3) -> None:
    _require(len(value) == length, key, list(value), f"must have {length} numbers")


def _range(value: list[float], key: str, lo: float = -math.inf, hi: float = math.inf) -> None:
    _require(len(value) == 2, key, list(value), "must be [low, high]")
    _require(value[0] <= value[1], key, list(value), "low must not exceed high")
    _require(lo <= value[0] and value[1] <= hi, key, list(value), f"must lie within [{lo}, {hi}]")


def _unit_interval(value: float, key: str, open_low: bool = False, open_high: bool = False) -> None:
    low_ok = value > 0 if open_low else value >= 0
    high_ok = value < 1 if open_high else value <= 1
    interval = ("(" if open_low else "[") + "0, 1" + (")" if open_high else "]")
    _require(low_ok and high_ok, key, value, f"must lie in {interval}")


@dataclass
class FruitConfig:
    position: list[float]
    width: float  # across the shoulders, m
    height: float  # m
    lobes: int
    lobe_depth: float  # relative radial depth of the lobes
    color: list[float]
    stem_color: list[float]
    stalk: bool  # a vertical plant stalk behind the fruit, for a less bare image

    def check(self, key: str) -> None:
        _vector(self.position, f"{key}.position")
        _positive(self.width, f"{key}.width")
        _positive(self.height, f"{key}.height")
        _require(self.lobes >= 0, f"{key}.lobes", self.lobes, "must be >= 0")
        _require(0 <= self.lobe_depth < 0.5, f"{key}.lobe_depth", self.lobe_depth, "must lie in [0, 0.5)")
        _vector(self.color, f"{key}.color")
        _vector(self.stem_color, f"{key}.stem_color")


@dataclass
class LeafConfig:
    reference_position: list[float]
    length: float  # blade length, m
    width: float  # blade width, m
    cup: float  # how far the blade edges rise above the midrib, m
    vertical_offset: list[float]
    horizontal_offset: list[float]
    angle_offset: list[float]
    color: list[float]

    def check(self, key: str) -> None:
        _vector(self.reference_position, f"{key}.reference_position")
        _positive(self.length, f"{key}.length")
        _positive(self.width, f"{key}.width")
        _require(self.cup >= 0, f"{key}.cup", self.cup, "must be >= 0")
        _range(self.vertical_offset, f"{key}.vertical_offset")
        _range(self.horizontal_offset, f"{key}.horizontal_offset")
        _range(self.angle_offset, f"{key}.angle_offset", -math.pi, math.pi)
        _vector(self.color, f"{key}.color")


@dataclass
class SceneConfig:
    fruit: FruitConfig
    leaf: LeafConfig
    start_position: list[float]
    # Uniform offset added to each start coordinate (paper Series 2 uses [-0.05, 0.05]).
    start_offset: list[float]

    def check(self, key: str) -> None:
        self.fruit.check(f"{key}.fruit")
        self.leaf.check(f"{key}.leaf")
        _vector(self.start_position, f"{key}.start_position")
        _range(self.start_offset, f"{key}.start_offset")


@dataclass
class CameraConfig:
    radius: float  # paper Table 1
    angle_step_deg: float
    image_size: int
    fov_deg: float
    near: float
    far: float

    def check(self, key: str) -> None:
        _positive(self.radius, f"{key}.radius")
        _require(0 < self.angle_step_deg < 90, f"{key}.angle_step_deg", self.angle_step_deg, "must lie in (0, 90)")
        _require(32 <= self.image_size <= 2048, f"{key}.image_size", self.image_size, "must lie in [32, 2048]")
        _require(1 <= self.fov_deg <= 170, f"{key}.fov_deg", self.fov_deg, "must lie in [1, 170]")
        _positive(self.near, f"{key}.near")
        _require(self.far > self.near, f"{key}.far", self.far, f"must exceed {key}.near")


@dataclass
class RendererConfig:
    backend: str  # tiny: pybullet's TinyRenderer (CPU); egl: the EGL plugin (GPU if present)
    light_direction: list[float]
    ambient: float
    diffuse: float
    specular: float

    def check(self, key: str) -> None:
        _require(self.backend in ("tiny", "egl"), f"{key}.backend", self.backend, "must be 'tiny' or 'egl'")
        _vector(self.light_direction, f"{key}.light_direction")
        for name in ("ambient", "diffuse", "specular"):
            _unit_interval(getattr(self, name), f"{key}.{name}")


@dataclass
class SegmentationConfig:
    low_hue: list[int]  # OpenCV hue, 0-180
    high_hue: list[int]  # wrap-around red band
    min_saturation: int
    min_value: int
    kernel: int  # erode-then-dilate kernel, px
    min_area_px: int  # a largest contour smaller than this means "no fruit"

    def check(self, key: str) -> None:
        _range(self.low_hue, f"{key}.low_hue", 0, 180)
        _range(self.high_hue, f"{key}.high_hue", 0, 180)
        _require(0 <= self.min_saturation <= 255, f"{key}.min_saturation", self.min_saturation, "must lie in [0, 255]")
        _require(0 <= self.min_value <= 255, f"{key}.min_value", self.min_value, "must lie in [0, 255]")
        _require(self.kernel >= 1 and self.kernel % 2 == 1, f"{key}.kernel", self.kernel, "must be an odd number >= 1")
        _require(self.min_area_px >= 1, f"{key}.min_area_px", self.min_area_px, "must be >= 1")


@dataclass
class ControllerConfig:
    w1: float  # weight of the fruit size p(x), paper eq. 1
    w2: float  # weight of the arm mobility m(x)
    step_gain: float  # lambda: translation = lambda * grad f (grad in 1/m)
    grad_stop: float  # stop when the running mean of |grad f| falls below this
    grad_window: int  # N of that running mean (5 for 3DMTS, 3 for Deep-3DMTS)
    size_stop: float  # stop when the reference fruit size reaches this fraction
    max_steps: int
    orientation_gain: float  # fraction of the centroid angle corrected per step
    min_rotation: float  # rad; smaller corrections are ignored

    def check(self, key: str) -> None:
        _unit_interval(self.w1, f"{key}.w1")
        _unit_interval(self.w2, f"{key}.w2")
        _require(abs(self.w1 + self.w2 - 1.0) < 1e-9, f"{key}.w2", self.w2, f"w1 + w2 must equal 1 (w1={self.w1})")
        _positive(self.step_gain, f"{key}.step_gain")
        _require(self.grad_stop >= 0, f"{key}.grad_stop", self.grad_stop, "must be >= 0")
        _require(self.grad_window >= 1, f"{key}.grad_window", self.grad_window, "must be >= 1")
        _unit_interval(self.size_stop, f"{key}.size_stop", open_low=True)
        _require(1 <= self.max_steps <= 10000, f"{key}.max_steps", self.max_steps, "must lie in [1, 10000]")
        _unit_interval(self.orientation_gain, f"{key}.orientation_gain")
        _require(self.min_rotation >= 0, f"{key}.min_rotation", self.min_rotation, "must be >= 0")


@dataclass
class TrialsConfig:
    n_trials: int
    seed: int  # first scene seed; candidates are seed, seed + 1, ...
    # A start is eligible when the fruit is partly, not fully, hidden by the leaf. "Not occluded"
    # means less than min_occlusion of the fruit hidden; "fully hidden" means more than
    # max_occlusion hidden or nothing segmentable left (simulator masks, reference camera).
    min_occlusion: float
    max_occlusion: float
    max_candidates: int  # give up when this many seeds produced too few eligible scenes

    def check(self, key: str) -> None:
        _require(1 <= self.n_trials <= 100000, f"{key}.n_trials", self.n_trials, "must lie in [1, 100000]")
        _require(self.seed >= 0, f"{key}.seed", self.seed, "must be >= 0")
        _unit_interval(self.min_occlusion, f"{key}.min_occlusion", open_high=True)
        _unit_interval(self.max_occlusion, f"{key}.max_occlusion", open_low=True)
        _require(
            self.min_occlusion < self.max_occlusion, f"{key}.max_occlusion", self.max_occlusion,
            f"must exceed {key}.min_occlusion",
        )
        _require(self.max_candidates >= self.n_trials, f"{key}.max_candidates", self.max_candidates,
                 f"must be >= {key}.n_trials")


@dataclass
class DatasetConfig:
    n_trajectories: int  # eligible 3DMTS trajectories to record (paper: 55)
    seed: int  # first scene seed of the data; evaluation seeds must never reach this range
    # Samples per trajectory (paper: 30) = the first step + n_early + n_middle + n_last.
    samples_per_trajectory: int
    early_steps: list[int]  # 1-based step window the early samples are drawn from (paper: 2-15)
    n_early: int
    n_middle: int
    n_last: int
    val_fraction: float  # share of the validation split (paper: 0.3)
    split_by: str  # sample: at random over samples (paper); trajectory: whole trajectories
    workers: int  # simulation worker processes, 0 = one per CPU core; the dataset is the same for any number

    def check(self, key: str) -> None:
        _require(1 <= self.n_trajectories <= 100000, f"{key}.n_trajectories", self.n_trajectories,
                 "must lie in [1, 100000]")
        _require(self.seed >= 0, f"{key}.seed", self.seed, "must be >= 0")
        _require(self.samples_per_trajectory >= 2, f"{key}.samples_per_trajectory",
                 self.samples_per_trajectory, "must be >= 2")
        _range(self.early_steps, f"{key}.early_steps", 2)
        for name in ("n_early", "n_middle", "n_last"):
            _require(getattr(self, name) >= 0, f"{key}.{name}", getattr(self, name), "must be >= 0")
        window = self.early_steps[1] - self.early_steps[0] + 1
        _require(self.n_early <= window, f"{key}.n_early", self.n_early,
                 f"must not exceed the {window} steps of {key}.early_steps")
        total = 1 + self.n_early + self.n_middle + self.n_last
        _require(total == self.samples_per_trajectory, f"{key}.samples_per_trajectory",
                 self.samples_per_trajectory,
                 f"must equal 1 + n_early + n_middle + n_last = {total}")
        _unit_interval(self.val_fraction, f"{key}.val_fraction", open_low=True, open_high=True)
        _require(self.split_by in ("sample", "trajectory"), f"{key}.split_by", self.split_by,
                 "must be 'sample' or 'trajectory'")
        _require(0 <= self.workers <= 256, f"{key}.workers", self.workers,
                 "must lie in [0, 256] (0 = one per CPU core)")


@dataclass
class ModelConfig:
    n_outputs: int  # regressed values: 3 = (grad_x, grad_y, grad_z)
    pretrained: str  # auto: ImageNet weights if found locally, else random init; true: required; false: never
    weights_path: str | None  # an explicit ResNet18 ImageNet weight file; null = the torch hub cache
    input_size: int  # the CNN input, px (images are resized to it)

    def __post_init__(self) -> None:
        # YAML and the command line read true/false as booleans; the schema keeps the words.
        self.pretrained = str(self.pretrained).lower()

    def check(self, key: str) -> None:
        _require(1 <= self.n_outputs <= 3, f"{key}.n_outputs", self.n_outputs, "must lie in [1, 3]")
        _require(self.pretrained in ("auto", "true", "false"), f"{key}.pretrained", self.pretrained,
                 "must be auto, true or false")
        _require(32 <= self.input_size <= 1024, f"{key}.input_size", self.input_size, "must lie in [32, 1024]")
        if self.pretrained == "true":
            from mts.models.weights import find_weights, missing_weights_message

            try:
                find_weights("true", self.weights_path)
            except FileNotFoundError:
                raise ConfigError(f"{key}.pretrained=true: {missing_weights_message(self.weights_path)}") from None


@dataclass
class TrainConfig:
    epochs: int  # paper Table 2: 50 (search range 25-100)
    batch_size: int  # 64 (40-128)
    lr: float  # 1e-5 (1e-7 to 1e-3)
    momentum: float
    lr_decay_epoch: int  # the lr is multiplied by lr_decay_factor after this many epochs
    lr_decay_factor: float
    jitter_px: int  # random translation of training images, px (0-10)
    precision: str  # auto: bf16-mixed where the hardware does it well, else 32-true
    seed: int
    dataset_dir: str | None  # train on this existing dataset folder instead of generating one
    limit_train_batches: float  # < 1 for smoke runs: fraction of batches per epoch
    limit_val_batches: float

    def check(self, key: str) -> None:
        _require(1 <= self.epochs <= 10000, f"{key}.epochs", self.epochs, "must lie in [1, 10000]")
        _require(1 <= self.batch_size <= 4096, f"{key}.batch_size", self.batch_size, "must lie in [1, 4096]")
        _require(0 < self.lr < 1, f"{key}.lr", self.lr, "must lie in (0, 1)")
        _unit_interval(self.momentum, f"{key}.momentum", open_high=True)
        _require(self.lr_decay_epoch >= 1, f"{key}.lr_decay_epoch", self.lr_decay_epoch, "must be >= 1")
        _unit_interval(self.lr_decay_factor, f"{key}.lr_decay_factor", open_low=True)
        _require(0 <= self.jitter_px <= 64, f"{key}.jitter_px", self.jitter_px, "must lie in [0, 64]")
        _require(self.precision in ("auto", "bf16-mixed", "32-true"), f"{key}.precision", self.precision,
                 "must be auto, bf16-mixed or 32-true")
        _require(self.seed >= 0, f"{key}.seed", self.seed, "must be >= 0")
        if self.dataset_dir is not None:
            _require((Path(self.dataset_dir) / "samples.csv").is_file(), f"{key}.dataset_dir", self.dataset_dir,
                     "must be a dataset folder holding samples.csv")
        _unit_interval(self.limit_train_batches, f"{key}.limit_train_batches", open_low=True)
        _unit_interval(self.limit_val_batches, f"{key}.limit_val_batches", open_low=True)


@dataclass
class EvaluationConfig:
    series: str  # series1 (Table 1 start) or series2 (random start offset)
    # Uniform offset on each start coordinate of the evaluation trials only (Series 2:
    # [-0.05, 0.05]); the training data always starts where scene.start_offset says.
    start_offset: list[float]
    examples: list[int]  # trials shown as Ex 1-4 in Table 3 and Fig. 4 (Series 1)
    checkpoint: str | None  # evaluate this trained checkpoint instead of the cached pipeline model
    grad_window: int  # N of the running-mean stop rule for Deep-3DMTS (reference doc: 3)
    device: str  # where the CNN runs: auto (GPU if present), cpu or cuda
    workers: int  # trial worker processes, 0 = one per CPU core (1 with a GPU); results are the same for any number

    def check(self, key: str) -> None:
        _require(self.series in ("series1", "series2"), f"{key}.series", self.series,
                 "must be series1 or series2")
        _range(self.start_offset, f"{key}.start_offset")
        _require(all(e >= 0 for e in self.examples), f"{key}.examples", list(self.examples),
                 "trial indices must be >= 0")
        if self.checkpoint is not None:
            _require(Path(self.checkpoint).is_file(), f"{key}.checkpoint", self.checkpoint,
                     "must be an existing checkpoint file")
        _require(self.grad_window >= 1, f"{key}.grad_window", self.grad_window, "must be >= 1")
        _require(self.device in ("auto", "cpu", "cuda"), f"{key}.device", self.device,
                 "must be auto, cpu or cuda")
        _require(0 <= self.workers <= 256, f"{key}.workers", self.workers,
                 "must lie in [0, 256] (0 = one per CPU core)")


@dataclass
class BenchConfig:
    trials: int  # eligible scenes whose steps are timed for each method
    render_repeats: int  # bare renders timed for the render limit
    datagen_trajectories: int  # trajectories of the timed data generation runs (serial, 2 workers)
    train_batches: int  # training batches timed in the Lightning and bare loops
    series_run: str | None  # a table3_series2 run folder to read stage times from; null = run it

    def check(self, key: str) -> None:
        for name in ("trials", "render_repeats", "datagen_trajectories", "train_batches"):
            _require(getattr(self, name) >= 1, f"{key}.{name}", getattr(self, name), "must be >= 1")
        if self.series_run is not None:
            _require((Path(self.series_run) / "stages.json").is_file(), f"{key}.series_run", self.series_run,
                     "must be a series run folder holding stages.json")


@dataclass
class PathsConfig:
    cache_dir: str

    def check(self, key: str) -> None:
        _require(bool(self.cache_dir), f"{key}.cache_dir", self.cache_dir, "must not be empty")
        _require(_creatable_dir(Path(self.cache_dir)), f"{key}.cache_dir", self.cache_dir,
                 "must be a writable folder (or creatable inside one)")


def _creatable_dir(path: Path) -> bool:
    """The folder exists and is writable, or its nearest existing ancestor is a writable folder."""
    path = path.absolute()
    while not path.exists():
        path = path.parent
    return path.is_dir() and os.access(path, os.W_OK | os.X_OK)


TASKS = ("baseline", "datagen", "finetune", "series", "paper", "bench")


@dataclass
class RootConfig:
    task: str
    scene: SceneConfig
    camera: CameraConfig
    renderer: RendererConfig
    segmentation: SegmentationConfig
    controller: ControllerConfig
    trials: TrialsConfig
    dataset: DatasetConfig
    model: ModelConfig
    train: TrainConfig
    evaluation: EvaluationConfig
    bench: BenchConfig
    paths: PathsConfig
    progress: bool  # progress bars on stderr
    paper_series: list[str]  # for task=paper: the experiment files of the series to run

    def check_paper(self) -> None:
        from mts.config_files import available_experiments

        known = available_experiments()
        for name in self.paper_series:
            _require(name in known, "paper_series", name, f"must name experiments among {', '.join(known)}")

    def check(self) -> None:
        _require(self.task in TASKS, "task", self.task, f"must be one of {', '.join(TASKS)}")
        for name in ("scene", "camera", "renderer", "segmentation", "controller", "trials", "dataset",
                     "model", "train", "evaluation", "bench", "paths"):
            getattr(self, name).check(name)
        self.check_paper()


def validate_config(cfg: DictConfig | dict) -> RootConfig:
    """Type-check and range-check a composed config; return it as typed dataclasses."""
    raw = OmegaConf.create(cfg) if isinstance(cfg, dict) else cfg.copy()
    if "hydra" in raw:
        with read_write(raw), open_dict(raw):
            del raw["hydra"]
    try:
        merged = OmegaConf.merge(OmegaConf.structured(RootConfig), raw)
        root: RootConfig = OmegaConf.to_object(merged)  # type: ignore[assignment]
    except OmegaConfBaseException as err:
        key = getattr(err, "full_key", None) or "config"
        message = str(getattr(err, "msg", err)).splitlines()[0]
        raise ConfigError(f"{key}: {message}") from None
    root.check()
    return root
