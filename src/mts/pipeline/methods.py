"""A run's methods, from its method files: the learned ones' checkpoints (given or trained, before
any trial), the Deep-3DMTS factory, and the methods built for one process."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

from mts.config.methods import MethodSpec, load_methods, running_search_path
from mts.config.schema import RootConfig
from mts.control.episode import Method
from mts.control.methods import MethodContext, build_method
from mts.control.sources import CnnSource
from mts.vision.segmentation import FruitSegmenter

log = logging.getLogger(__name__)


def cnn_method(context: MethodContext, name: str, label: str, grad_window: int, checkpoint: str | None,
               recipe: str | None) -> Method:
    """Deep-3DMTS: the network's gradient from the reference image (checkpoint and recipe were
    resolved into `context.checkpoint` before any trial)."""
    from mts.models.predictor import CnnPredictor

    predictor = CnnPredictor(context.checkpoint, context.device)
    return Method(name, label, CnnSource(predictor, FruitSegmenter(context.cfg.segmentation)), grad_window)


@dataclass(frozen=True)
class RunMethods:
    """The run's method files in order, the reference's name, and each learned method's checkpoint."""

    specs: list[MethodSpec]
    reference: str
    checkpoints: dict[str, Path]

    def build(self, cfg: RootConfig, device: str) -> list[Method]:
        """The methods for this process (each worker builds its own)."""
        return [build_method(s, MethodContext(cfg, self.checkpoints.get(s.name), device)) for s in self.specs]

    @property
    def compared(self) -> list[MethodSpec]:
        return [s for s in self.specs if s.name != self.reference]


def resolve_checkpoint(cfg: RootConfig, spec: MethodSpec, stages: dict) -> Path:
    """A learned method's checkpoint: its own, else evaluation.checkpoint, else trained by the run's
    recipe (the dataset and training stages, both cached)."""
    if spec.checkpoint is not None:
        log.info("method %s: evaluating its checkpoint %s", spec.name, spec.checkpoint)
        return Path(spec.checkpoint)
    if cfg.evaluation.checkpoint is not None:
        log.info("stages dataset and train: skipped, evaluating checkpoint %s", cfg.evaluation.checkpoint)
        return Path(cfg.evaluation.checkpoint)
    from mts.pipeline.training import ensure_model

    model_dir, _ = ensure_model(cfg, stages)
    return model_dir / "checkpoints" / "best.ckpt"


def run_methods(cfg: RootConfig, stages: dict, folders: list[Path] | None = None) -> RunMethods:
    """`evaluation.methods` resolved and every learned method's checkpoint ready."""
    specs = load_methods(cfg, folders or running_search_path())
    checkpoints = {s.name: resolve_checkpoint(cfg, s, stages) for s in specs if s.learned}
    return RunMethods(specs, cfg.evaluation.reference, checkpoints)
