"""Building servo methods from their method files (mts.config.methods).

A method file's `_target_` is a factory: called with a `MethodContext` and the file's other keys
(`name`, `label`, `grad_window` and its own), it returns an `mts.control.episode.Method`. The
3DMTS array is built here; learned methods are built in `mts.pipeline.methods` (they need a
network), and a user's factory may live anywhere on PYTHONPATH.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

from hydra.errors import InstantiationException
from hydra.utils import instantiate

from mts.core.checks import ConfigError, Within
from mts.config.methods import MethodSpec
from mts.config.schema import ControllerConfig, RootConfig, SegmentationConfig
from mts.config.setting import data_setting
from mts.control.episode import Method
from mts.control.sources import ArraySource
from mts.control.gradient import array_geometry
from mts.vision.segmentation import FruitSegmenter


@dataclass(frozen=True)
class MethodContext:
    """What a factory may use: the run's config, the segmentation of the scenes the method runs in
    (evaluation.segmentation where the evaluation names one, else the run's), the checkpoint of a
    learned method (resolved or trained by the pipeline before any trial) and the device its
    network runs on."""

    cfg: RootConfig
    segmentation: SegmentationConfig
    checkpoint: Path | None = None
    device: str = "cpu"
    prepared: Any = None  # what the file's `prepare` callable returned (the hybrid: its calibration)


def array_source(cfg: RootConfig, segmentation: SegmentationConfig,
                 controller: ControllerConfig | None = None) -> ArraySource:
    """The run's camera array, segmenting as `segmentation` says, weighing eq. 1 as `controller`
    (None: the run's) says."""
    controller = controller if controller is not None else cfg.controller
    offsets, reference = array_geometry(cfg.camera)
    return ArraySource(offsets, FruitSegmenter(segmentation), controller.w1, controller.w2, reference=reference)


def array_method(context: MethodContext, name: str, label: str, grad_window: int,
                 start_shift: Annotated[float, Within(0.0, 0.05)] = 0.0) -> Method:
    """3DMTS: the camera array's least-squares gradient; with `start_shift` [m] it starts that far
    from the trial's start in a seeded direction (3DMTS against itself: its noise floor)."""
    return Method(name, label, array_source(context.cfg, context.segmentation), grad_window, start_shift)


def data_servo(cfg: RootConfig) -> Method:
    """The 3DMTS servo whose trajectories are the training data (its window: controller.grad_window),
    segmenting as the data's setting says."""
    setting = data_setting(cfg)
    return Method("dataset_servo", "3DMTS", array_source(cfg, setting.segmentation, setting.controller),
                  cfg.controller.grad_window)


def build_method(spec: MethodSpec, context: MethodContext) -> Method:
    """The method of a resolved file, through Hydra's instantiate of its `_target_`."""
    target = spec.node["_target_"]
    try:
        factory = instantiate({"_target_": target, "_partial_": True, "_convert_": "all"}, **spec.own_keys())
    except InstantiationException as err:
        reason = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise ConfigError(f"method.{spec.name}._target_={target!r} is invalid: {reason}") from None
    method = factory(context)
    if not isinstance(method, Method):
        raise ConfigError(f"method.{spec.name}._target_={target!r} is invalid: it returned "
                          f"{type(method).__name__}, not an mts.control.episode.Method")
    return method
