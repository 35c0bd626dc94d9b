"""Schemas of the learning pipeline: dataset, model, training, evaluation, bench and paths."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Annotated, Any

from mts.core.checks import (ConfigError, Distinct, Each, FileAt, NonEmpty, OneOf, Span, Within, WritableFolder,
                             names_class, require)
from mts.paper_numbers import TABLE3

WORKERS = Within(0, 256, integer=True)  # worker processes, 0 = one per available CPU
AT_LEAST_ONE = Within(1, integer=True)
MAX_JITTER_PX = 64  # train.jitter_px's range: [0, MAX_JITTER_PX] input pixels
N_OUTPUTS_RANGE = (1, 6)  # model.n_outputs: a run's, and a checkpoint's (mts.models.checkpoint)
INPUT_SIZE_RANGE = (32, 1024)  # model.input_size, px: likewise
PRECISIONS = ("bf16-mixed", "32-true")  # what train.precision=auto resolves to, and a checkpoint stores


def check_stage_nodes(scene: Any, segmentation: Any, key: str) -> None:
    """A stage's own scene and segmentation nodes, where it names them (built where they are used)."""
    if scene is not None:
        names_class(scene, f"{key}.scene")
    if segmentation is not None:
        target = segmentation.get("target") if hasattr(segmentation, "get") else None
        names_class(target, f"{key}.segmentation.target")


@dataclass
class DatasetConfig:
    n_trajectories: Annotated[int, Within(1, 100000, integer=True)]  # eligible 3DMTS trajectories (paper: 55)
    # First scene seed of the data; evaluation seeds must never reach this range.
    seed: Annotated[int, Within(0, integer=True)]
    # Samples per trajectory (paper: 30) = the first step + n_early + n_middle + n_last.
    samples_per_trajectory: Annotated[int, Within(2, integer=True)]
    # 1-based step window the early samples are drawn from (paper: 2-15)
    early_steps: Annotated[list[int], Span(2)]
    n_early: Annotated[int, Within(0, integer=True)]
    n_middle: Annotated[int, Within(0, integer=True)]
    n_last: Annotated[int, Within(0, integer=True)]
    val_fraction: Annotated[float, Within(0, 1, open_low=True, open_high=True)]  # the validation share (paper: 0.3)
    # sample: at random over samples (paper); trajectory: whole trajectories
    split_by: Annotated[str, OneOf("sample", "trajectory")]
    # Simulation worker processes, 0 = one per available CPU; the dataset is the same for any number.
    workers: Annotated[int, WORKERS]
    # Extra samples past 3DMTS's best view (docs/overshoot.md): camera displacements [m] along
    # the optical axis from each trajectory's final pose, labelled with the array's gradient
    # measured there. [] = none (the paper's data).
    beyond_best_view: Annotated[list[float], Each(Within(0, 0.1, open_low=True))] = field(default_factory=list)
    # The scene and the segmentation the training data is drawn and servoed in; null: the run's
    # (dataset=randomized: Table 1 and the greenhouse, with the tracked target rule). The evaluation keeps its own.
    scene: Any = None  # a scene node (built by mts.pipeline.components) or None
    segmentation: Any = None  # a segmentation node (built by mts.pipeline.components) or None

    def shortest_trajectory(self) -> int:
        """Fewest recorded steps a trajectory needs for the sampling rule: 30 for the paper."""
        return max(self.samples_per_trajectory, self.early_steps[1] + self.n_middle + self.n_last)

    def val_count(self, n: int) -> int:
        """How many of n items go to the validation split: samples (split_by=sample) or whole
        trajectories (at least one)."""
        count = round(self.val_fraction * n)
        return count if self.split_by == "sample" else max(1, count)

    def fewest_split_sizes(self) -> tuple[int, int]:
        """(training, validation) samples of the smallest dataset this config makes (the views
        beyond the best view only add to both)."""
        per = self.samples_per_trajectory
        total = self.n_trajectories * per
        val = self.val_count(total) if self.split_by == "sample" else self.val_count(self.n_trajectories) * per
        return total - val, val

    def check(self, key: str) -> None:
        window = self.early_steps[1] - self.early_steps[0] + 1
        require(self.n_early <= window, f"{key}.n_early", self.n_early,
                 f"must not exceed the {window} steps of {key}.early_steps")
        total = 1 + self.n_early + self.n_middle + self.n_last
        require(total == self.samples_per_trajectory, f"{key}.samples_per_trajectory",
                 self.samples_per_trajectory,
                 f"must equal 1 + n_early + n_middle + n_last = {total}")
        # Training needs both splits. Checked at the fewest items the data can have: more (the views
        # beyond the best view) only move both counts further from empty.
        unit = "samples" if self.split_by == "sample" else "trajectories"
        fewest = self.n_trajectories * (self.samples_per_trajectory if self.split_by == "sample" else 1)
        n_val = self.val_count(fewest)
        require(0 < n_val < fewest, f"{key}.val_fraction", self.val_fraction,
                f"leaves a split empty: {n_val} of {fewest} {unit} to validation "
                f"(split_by={self.split_by}, n_trajectories={self.n_trajectories})")
        check_stage_nodes(self.scene, self.segmentation, key)


@dataclass
class ModelConfig:
    # Regressed values: 3 = (grad_x, grad_y, grad_z); 6 adds (drot_x, drot_y, fruit_size).
    n_outputs: Annotated[int, Within(*N_OUTPUTS_RANGE, integer=True)]
    # auto: ImageNet weights if found locally, else random init; true: required; false: never
    pretrained: Annotated[str, OneOf("auto", "true", "false")]
    weights_path: str | None  # an explicit ResNet18 ImageNet weight file; null = the torch hub cache
    input_size: Annotated[int, Within(*INPUT_SIZE_RANGE, integer=True)]  # the CNN input, px (images resized to it)

    def __post_init__(self) -> None:
        # YAML and the command line read true/false as booleans; the schema keeps the words.
        self.pretrained = str(self.pretrained).lower()

    def check(self, key: str) -> None:
        if self.pretrained == "true":
            from mts.core.weights_files import find_weights, missing_weights_message

            try:
                find_weights("true", self.weights_path)
            except FileNotFoundError:
                raise ConfigError(f"{key}.pretrained=true: {missing_weights_message(self.weights_path)}") from None


@dataclass
class TrainConfig:
    epochs: Annotated[int, Within(1, 10000, integer=True)]  # paper Table 2: 50 (search range 25-100)
    batch_size: Annotated[int, Within(1, 4096, integer=True)]  # 64 (40-128)
    lr: Annotated[float, Within(0, 1, open_low=True, open_high=True)]  # 1e-5 (1e-7 to 1e-3)
    momentum: Annotated[float, Within(0, 1, open_high=True)]
    lr_decay_epoch: int  # the lr is multiplied by lr_decay_factor after this many epochs
    lr_decay_factor: Annotated[float, Within(0, 1, open_low=True)]
    # Random translation of training images, input px.
    jitter_px: Annotated[int, Within(0, MAX_JITTER_PX, integer=True)]
    # auto: bf16-mixed where the hardware does it well, else 32-true
    precision: Annotated[str, OneOf("auto", *PRECISIONS)]
    seed: Annotated[int, Within(0, integer=True)]
    # train on this existing dataset folder instead of generating one
    dataset_dir: Annotated[str | None, FileAt("samples.csv")]
    limit_train_batches: Annotated[float, Within(0, 1, open_low=True)]  # < 1 for smoke runs: share of batches
    limit_val_batches: Annotated[float, Within(0, 1, open_low=True)]

    def check(self, key: str) -> None:
        require(1 <= self.lr_decay_epoch <= self.epochs, f"{key}.lr_decay_epoch", self.lr_decay_epoch,
                f"must name an epoch of the training: in [1, {key}.epochs={self.epochs}] (at {self.epochs} the lr "
                "never drops)")

    def check_batches(self, train_samples: int, val_samples: int, input_size: int, key: str = "train",
                      exact: bool = True) -> None:
        """Each limit_*_batches keeps at least one batch of its split (Lightning takes
        int(batches x fraction) of them and refuses none, after the data was made); and at an
        input size whose last feature map is 1x1 (ResNet18 halves it five times: 32 px), no
        training batch holds a single image, which batch norm cannot normalise. Not `exact`: the
        counts are the fewest the data can have, so only what holds for more is checked (a
        short last batch depends on the exact count)."""
        train_batches = math.ceil(train_samples / self.batch_size)
        last_trained = self.limit_train_batches >= 1 or int(train_batches * self.limit_train_batches) == train_batches
        lone = self.batch_size == 1 or (exact and last_trained and train_samples % self.batch_size == 1)
        require(math.ceil(input_size / 32) > 1 or not lone, f"{key}.batch_size", self.batch_size,
                f"leaves a training batch of one image ({train_samples} samples), which batch norm cannot "
                f"normalise at model.input_size={input_size} (a 1x1 last feature map): choose another "
                "batch_size, or an input size above 32")
        for split, samples in (("train", train_samples), ("val", val_samples)):
            fraction = getattr(self, f"limit_{split}_batches")
            batches = math.ceil(samples / self.batch_size)
            require(fraction >= 1 or int(batches * fraction) >= 1, f"{key}.limit_{split}_batches", fraction,
                    f"must be >= {1 / batches:.3g}: it keeps int({batches} x it) of the {batches} {split} batches "
                    f"({samples} samples at batch_size {self.batch_size}), and none would be left")


@dataclass
class EvaluationConfig:
    # the paper's Table 3 it is read beside: series1 (Table 1 start) or series2 (random start offset)
    series: Annotated[str, OneOf(*TABLE3)]
    # Uniform offset on each start coordinate of the evaluation trials only (Series 2:
    # [-0.05, 0.05]); the training data always starts where scene.start_offset says.
    start_offset: Annotated[list[float], Span()]
    # trials shown as Ex 1-4 in Table 3 and Fig. 4 (Series 1)
    examples: Annotated[list[int], Each(Within(0, integer=True))]
    # trials drawn as side-by-side GIFs in videos/ (default: the examples)
    videos: Annotated[list[int], Each(Within(0, integer=True))]
    checkpoint: Annotated[str | None, FileAt()]  # evaluate this trained checkpoint instead of the cached pipeline model
    methods: list[str]  # method files (conf/method/) run on every scene, in this order
    reference: str  # the method the paired Δ columns of Table 3 are taken against
    device: Annotated[str, OneOf("auto", "cpu", "cuda")]  # where the CNN runs: auto (GPU if present), cpu or cuda
    # trial worker processes, 0 = one per available CPU (1 with a GPU); results are the same for any number
    workers: Annotated[int, WORKERS]
    # The scene and the segmentation the trials are drawn and servoed in; null: the run's. The
    # training data keeps the run's `scene` and `segmentation` (and its models their keys).
    scene: Any  # a scene node (built by mts.pipeline.components) or None
    segmentation: Any  # a segmentation node (built by mts.pipeline.components) or None

    def check(self, key: str) -> None:
        check_stage_nodes(self.scene, self.segmentation, key)


# The Trainer flags that are `train` keys (conf/trainer/default.yaml interpolates them): the
# schema holds them equal, and a method's recipe that changes the key changes the flag with it.
TRAINER_MIRRORS = {"max_epochs": "epochs", "limit_train_batches": "limit_train_batches",
                   "limit_val_batches": "limit_val_batches"}


@dataclass
class BenchConfig:
    trials: Annotated[int, AT_LEAST_ONE]  # eligible scenes whose steps are timed for each method
    render_repeats: Annotated[int, AT_LEAST_ONE]  # bare renders timed for the render limit
    # trajectories of each timed data generation; None = the run's dataset's
    datagen_trajectories: Annotated[int | None, AT_LEAST_ONE]
    train_batches: Annotated[int, AT_LEAST_ONE]  # training batches timed in the Lightning and bare loops
    # fine-tuning recipes (conf/recipe/) whose pipelines and servo rates are compared
    recipes: Annotated[list[str], NonEmpty(), Distinct()]
    # method files whose servo steps are timed side by side (the reference must be one)
    methods: Annotated[list[str], NonEmpty()]
    robots: list[str]  # robot files (conf/robot/) whose servo rates are measured beside the floating camera's
    scenes: list[str]  # scene files (conf/scene/) whose render and servo rates are measured beside the run's
    executors: list[str]  # executor files (conf/executor/) whose data generation is timed between two local-pool runs


@dataclass
class PathsConfig:
    cache_dir: Annotated[str, WritableFolder()]


@dataclass
class SoakConfig:
    episodes: int  # scenes run by both methods in one process
    warmup: Annotated[int, AT_LEAST_ONE]  # episodes before the memory baseline
    window: Annotated[int, AT_LEAST_ONE]  # episodes in each of the early and late step-time medians

    def check(self, key: str) -> None:
        require(self.episodes >= self.warmup + self.window, f"{key}.episodes", self.episodes,
                f"must be >= {key}.warmup + {key}.window ({self.warmup + self.window})")
