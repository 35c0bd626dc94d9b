"""Where a stage's scenes happen: the scene file, the range its start offsets are drawn from, the
fruit's segmentation, and the camera and renderer that draw it.

The data and the evaluation read these at different keys of the same recorded config (each
stage's own scene and segmentation where it names them, the evaluation's start offset), so neither changes
the run's config to run somewhere else: each stage is handed its `Setting`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

from mts.config.world import CameraConfig, ControllerConfig, RendererConfig, SegmentationConfig

if TYPE_CHECKING:
    from mts.config.schema import RootConfig


@dataclass(frozen=True)
class Setting:
    scene: Any  # a built scene (mts.sim.scene_keys.SceneBase: draw(seed, start_offset))
    start_offset: tuple[float, float]  # m, the uniform range of each start coordinate's offset
    segmentation: SegmentationConfig
    camera: CameraConfig
    renderer: RendererConfig
    controller: ControllerConfig  # the servo's: its update and stop rules and eq. 1's weights


def data_setting(cfg: RootConfig) -> Setting:
    """The training data's: dataset.scene and dataset.segmentation where set (else the run's),
    starting where that scene's start_offset says; servoed by the paper's 3DMTS on the floating
    camera, w1 = 1 and w2 = 0 whatever the evaluation weighs, because the CNN learns the gradient
    of the fruit size alone (its labels)."""
    dataset = cfg.dataset
    scene = dataset.scene if dataset.scene is not None else cfg.scene
    return Setting(scene, tuple(scene.start_offset),
                   dataset.segmentation if dataset.segmentation is not None else cfg.segmentation,
                   cfg.camera, cfg.renderer, replace(cfg.controller, w1=1.0, w2=0.0))


def evaluation_setting(cfg: RootConfig) -> Setting:
    """The trials': evaluation.scene and evaluation.segmentation where set (else the run's),
    starting where evaluation.start_offset says (Series 2: +-5 cm)."""
    evaluation = cfg.evaluation
    return Setting(evaluation.scene if evaluation.scene is not None else cfg.scene,
                   tuple(evaluation.start_offset),
                   evaluation.segmentation if evaluation.segmentation is not None else cfg.segmentation,
                   cfg.camera, cfg.renderer, cfg.controller)
