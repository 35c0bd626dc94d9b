"""A run's methods, from its method files: the learned ones' checkpoints (given or trained, before
any trial), the Deep-3DMTS factory, and the methods built for one process."""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Annotated, Any


from mts.core.checks import ConfigError, NonEmpty, Within
from mts.core.components import locate
from mts.config.learning import TRAINER_MIRRORS
from mts.config.methods import MethodSpec, method_specs, methods_record, read_methods_record, recipe_changes
from mts.core.run_record import METHODS_FILE, PREPARED
from mts.config.schema import RootConfig
from mts.config.setting import Setting
from mts.control.episode import Method
from mts.control.methods import MethodContext, build_method
from mts.control.methods import array_source
from mts.control.sources import CnnFullSource, CnnSource, HybridSource
from mts.core.errors import UserError
from mts.core.files import write_text
from mts.vision.segmentation import FruitSegmenter

log = logging.getLogger(__name__)



def cnn_method(context: MethodContext, name: str, label: str, grad_window: int, checkpoint: str | None,
               recipe: str | None) -> Method:
    """Deep-3DMTS: the network's gradient from the reference image (checkpoint and recipe were
    resolved into `context.checkpoint` before any trial)."""
    from mts.models.predictor import CnnPredictor

    predictor = CnnPredictor(context.checkpoint, context.device)
    return Method(name, label, CnnSource(predictor, FruitSegmenter(context.segmentation)), grad_window)


def full_cnn_method(context: MethodContext, name: str, label: str, grad_window: int, checkpoint: str | None,
                    recipe: str | None) -> Method:
    """deep_3dmts_full: gradient, orientation correction and fruit size from a 6-output network,
    no segmentation in the loop (the metrics segment the recorded views after the episode)."""
    from mts.models.predictor import CnnPredictor

    predictor = CnnPredictor(context.checkpoint, context.device, n_outputs=6)
    return Method(name, label, CnnFullSource(predictor), grad_window, segments=False)


@dataclass(frozen=True)
class RunMethods:
    """The run's method files in order, the reference's name, and each learned method's checkpoint."""

    specs: list[MethodSpec]
    reference: str
    checkpoints: dict[str, Path]
    prepared: dict[str, Any] = field(default_factory=dict)  # name -> its `prepare` callable's result

    def build(self, cfg: RootConfig, setting: Setting, device: str) -> list[Method]:
        """The methods for this process, to run in `setting` (each worker builds its own)."""
        return [build_method(s, MethodContext(cfg, setting.segmentation, self.checkpoints.get(s.name), device,
                                              self.prepared.get(s.name)))
                for s in self.specs]

    def networks(self) -> dict[str, Path]:
        """Every checkpoint the run's methods steer by: each learned method's own, then those its
        `prepare` result names in a `checkpoints` attribute (the ensemble's other members, as
        '<name>/member<i>'), so that the evaluation seeds are kept off all their training data."""
        extra = {f"{name}/member{i}": Path(path) for name, value in self.prepared.items()
                 for i, path in enumerate(getattr(value, "checkpoints", ()), start=1)}
        return {**self.checkpoints, **extra}

    @property
    def compared(self) -> list[MethodSpec]:
        return [s for s in self.specs if s.name != self.reference]

    def write(self, run_dir: Path) -> None:
        """methods.yaml (the method files as they ran and each learned method's checkpoint) and
        each `prepare` result under prepared/: beside the run's record, all a trial worker reads."""
        write_text(methods_record(self.specs, self.reference, self.checkpoints), run_dir / METHODS_FILE)
        for spec in self.specs:
            if spec.name in self.prepared:
                (run_dir / PREPARED).mkdir(exist_ok=True)
                self.prepared[spec.name].write(run_dir / PREPARED / spec.name)

    @classmethod
    def read(cls, run_dir: Path) -> "RunMethods":
        """The methods a run wrote (`write`), as a trial worker builds them: nothing is resolved,
        trained or fitted again."""
        path = run_dir / METHODS_FILE
        try:
            text = path.read_text()
        except OSError as err:
            raise UserError(f"{path}: the run's methods are not there ({type(err).__name__})") from None
        specs, reference, checkpoints = read_methods_record(text, str(path))
        prepared = {s.name: locate(s.read_prepared)(run_dir / PREPARED / s.name) for s in specs if s.read_prepared}
        return cls(specs, reference, checkpoints, prepared)


def recipe_config(cfg: RootConfig, spec: MethodSpec) -> RootConfig:
    """The config a learned method's recipe trains with: the run's, with the model and train keys
    its file sets (deep_3dmts_full: n_outputs 6, a jitter of 7.5 deg), which give the model its own
    cache key."""
    changes = recipe_changes(spec.node, cfg, f"method.{spec.name}")
    if not changes:
        return cfg
    recipe = replace(cfg, **{group: replace(getattr(cfg, group), **keys) for group, keys in changes.items()})
    # The Trainer's copies of train keys (its epochs, its batch limits) follow the recipe's values.
    mirrored = {flag: getattr(recipe.train, key) for flag, key in TRAINER_MIRRORS.items()
                if key in changes.get("train", {})}
    return replace(recipe, trainer={**recipe.trainer, **mirrored}) if mirrored else recipe


def resolve_checkpoint(cfg: RootConfig, spec: MethodSpec, stages: dict) -> Path:
    """A learned method's checkpoint: its own, else evaluation.checkpoint, else trained by the run's
    recipe with its file's model and train keys (the dataset and training stages, both cached)."""
    if spec.checkpoint is not None:
        log.info("method %s: evaluating its checkpoint %s", spec.name, spec.checkpoint)
        return Path(spec.checkpoint)
    if cfg.evaluation.checkpoint is not None:
        log.info("stages dataset and train: skipped, evaluating checkpoint %s", cfg.evaluation.checkpoint)
        return Path(cfg.evaluation.checkpoint)
    from mts.pipeline.training import ensure_model

    model_dir, _ = ensure_model(recipe_config(cfg, spec), stages)
    return model_dir / "checkpoints" / "best.ckpt"


def prepared_record(value: Any) -> Any:
    """What a run's files keep of a `prepare` result: its own `record()` if it has one, else its text."""
    return value.record() if hasattr(value, "record") else str(value)


def run_methods(cfg: RootConfig, stages: dict, key: str = "evaluation.methods") -> RunMethods:
    """The methods at `key` of the run's config (checked when the run started: load_methods) and
    every learned method's checkpoint ready."""
    specs = method_specs(cfg, key)
    checkpoints = {s.name: resolve_checkpoint(cfg, s, stages) for s in specs if s.learned}
    prepared = {}
    for spec in specs:
        if spec.prepare is not None:
            t0 = time.perf_counter()
            prepared[spec.name] = locate(spec.prepare)(cfg, spec, checkpoints.get(spec.name))
            if not callable(getattr(prepared[spec.name], "write", None)):
                raise ConfigError(f"method.{spec.name}.prepare={spec.prepare!r} is invalid: its result has no "
                                  "write(path), so the run folder cannot hand it to the trial workers")
            log.info("method %s: prepared by %s in %.0f s: %s", spec.name, spec.prepare, time.perf_counter() - t0,
                     prepared_record(prepared[spec.name]))
    return RunMethods(specs, cfg.evaluation.reference, checkpoints, prepared)


def hybrid_method(context: MethodContext, name: str, label: str, grad_window: int, checkpoint: str | None,
                  recipe: str | None, calibration_seed: Annotated[int, Within(0, integer=True)],
                  calibration_trajectories: Annotated[int, Within(1, 1000, integer=True)],
                  error_tolerance: Annotated[float, Within(0.0, 2.0)] | None = None,
                  step_tolerance_mm: Annotated[float, Within(0.0, 100.0)] | None = None,
                  ensemble_seeds: Annotated[list[int], NonEmpty()] | None = None) -> Method:
    """Deep-3DMTS that knows when it does not know: where the network's uncertainty (the estimator
    its `prepare` hook fitted, context.prepared) passes the threshold set on 3DMTS's paths in
    `calibration_trajectories` fresh scenes from `calibration_seed` (mts.pipeline.uncertainty),
    the step is the 3DMTS array's instead. The tolerances are the hooks' (each hook requires its
    own): error_tolerance a mean cosine error, step_tolerance_mm a mean step error."""
    from mts.models.predictor import CnnPredictor

    calibration = context.prepared
    predict = calibration.estimator(CnnPredictor(context.checkpoint, context.device), context.device)
    source = HybridSource(predict, calibration.threshold, array_source(context.cfg, context.segmentation),
                          FruitSegmenter(context.segmentation))
    return Method(name, label, source, grad_window)
