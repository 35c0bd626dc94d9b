"""The compared methods, built from the config: the 3DMTS array and Deep-3DMTS around a predictor."""

from __future__ import annotations

from mts.config.schema import RootConfig
from mts.control.episode import Method
from mts.control.sources import ArraySource, CnnSource
from mts.geometry import camera_array_offsets, reference_index
from mts.vision.segmentation import FruitSegmenter


def array_source(cfg: RootConfig) -> ArraySource:
    camera = cfg.camera
    offsets = camera_array_offsets(camera.radius, camera.angle_step_deg, camera.layout)
    return ArraySource(offsets, FruitSegmenter(cfg.segmentation), cfg.controller.w1, cfg.controller.w2,
                       reference=reference_index(camera.layout))


def baseline_method(cfg: RootConfig) -> Method:
    return Method(array_source(cfg), cfg.controller.grad_window)


def compared_methods(cfg: RootConfig, predict) -> list[Method]:
    """The baseline and Deep-3DMTS (around a CNN predictor: rgb -> gradient, stage seconds)."""
    deep = CnnSource(predict, FruitSegmenter(cfg.segmentation))
    return [baseline_method(cfg), Method(deep, cfg.evaluation.grad_window)]
