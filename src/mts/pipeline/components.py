"""The one seam where a run's config becomes the objects it names: its scenes (the run's, the
data's and the evaluation's), their target rules, its executor and its renderer backend, each
built as the class its `_target_` names and checked with its own keys; and the body that carries
the camera (robot). `validate_config` checks
the plain values and imports none of these; every stage works on the config `built` returns."""

from __future__ import annotations

import itertools

import numpy as np
from omegaconf import DictConfig

from mts.core.checks import check_group
from mts.config.schema import RootConfig, validate_config
from mts.config.world import SegmentationConfig
from mts.core.components import importable, structured, typed_node
from mts.core.errors import ConfigError
from mts.pipeline.executors import ExecutorBase
from mts.embodiment import Embodiment
from mts.sim.scene import typed_scene
from mts.sim.table1 import start_pose
from mts.vision.targets import TargetRule

RENDERER_PROTOCOL = ("connect", "visual_shape", "after_image")  # a backend's methods (mts.sim.renderers)


def validated(cfg: DictConfig) -> RootConfig:
    """A composed config checked (validate_config), its objects built and what they cannot run
    refused: what a process that composes a config of its own works on. A worker builds from the
    record of a config checked so (`built`), and checks nothing again."""
    checked = validate_config(cfg)
    robot_target = checked.robot["_target_"]  # as the config names it: built() replaces the node
    root = built(checked)
    _check_robot(root, robot_target)
    return root


def built(cfg: RootConfig) -> RootConfig:
    """`cfg` with its `_target_` nodes built (in place: the config it was read from is unchanged)."""
    cfg.executor = typed_node(cfg.executor, "executor", ExecutorBase, "an executor class (an ExecutorBase "
                                                                      "dataclass with pool())")
    cfg.scene = typed_scene(cfg.scene)
    cfg.segmentation.target = _target_rule(cfg.segmentation.target, "segmentation.target")
    for name in ("dataset", "evaluation"):  # a stage's own scene and segmentation, where it names them
        stage = getattr(cfg, name)
        if stage.scene is not None:
            stage.scene = typed_scene(stage.scene, f"{name}.scene")
        if stage.segmentation is not None:
            stage.segmentation = _segmentation(stage.segmentation, f"{name}.segmentation")
    _check_backend(cfg.renderer.backend, "renderer.backend")
    cfg.robot = _robot(cfg)
    return cfg


def _robot(cfg: RootConfig) -> Embodiment:
    """The body that carries the camera."""
    return typed_node(cfg.robot, "robot", Embodiment, "a robot (an mts.embodiment.Embodiment dataclass)")


def _check_robot(cfg: RootConfig, target: str) -> None:
    """The built robot (configured as `target`) refused where eq. 1's mobility term needs what it
    has not, or where a start of the evaluation (the corners of its start box) is out of its reach
    (an IK solve each)."""
    robot = cfg.robot
    if cfg.controller.w2 > 0 and not robot.has_mobility:
        raise ConfigError(f"controller.w2={cfg.controller.w2!r} is invalid: robot {target} has no "
                          "mobility term m(x); use w2=0 or a robot with one (robot=panda)")
    if callable(getattr(robot, "check_reaches", None)):
        scene = cfg.evaluation.scene if cfg.evaluation.scene is not None else cfg.scene
        low, high = cfg.evaluation.start_offset
        corners = {tuple(c) for c in itertools.product((low, high), repeat=3)}
        robot.check_reaches([start_pose(scene.start_position, np.array(c)) for c in sorted(corners)], "robot")


def _target_rule(node: dict, key: str) -> TargetRule:
    return typed_node(node, key, TargetRule, "a target rule (a TargetRule dataclass with choose)")


def _segmentation(node: dict, key: str) -> SegmentationConfig:
    segmentation = structured(SegmentationConfig, node, key)
    check_group(segmentation, key)
    segmentation.target = _target_rule(segmentation.target, f"{key}.target")
    return segmentation


def _check_backend(path: str, key: str) -> None:
    backend = importable(path, key)
    if not (isinstance(backend, type) and all(callable(getattr(backend, m, None)) for m in RENDERER_PROTOCOL)):
        raise ConfigError(f"{key}={path!r} is invalid: must name a renderer class (with "
                          f"{', '.join(RENDERER_PROTOCOL)})")
