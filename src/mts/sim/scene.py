"""The simulated scene of one seed, rendered by pybullet.

The scene protocol: `scene._target_` names a dataclass (a `SceneBase` with its own keys and
`check(key)`) whose `draw(seed, start_offset)` returns the `SceneLayout`: everything random about
that scene, drawn from the seed through an explicit numpy Generator, as the bodies to build, the
light and the start pose (offset in each coordinate uniformly within `start_offset`, the range
of the stage that asks: the data's scene.start_offset, the trials' evaluation.start_offset). A
user's crop is a YAML file and such a class; nothing in `mts` lists scenes.

The camera images come from one world that does nothing else. Ground truth ("how many target
pixels at this pose, with and without the occluders") comes from two worlds of its own, so that
no observation depends on a ground-truth query and no body is ever moved.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mts.config.setting import Setting
from mts.core.components import typed_node
from mts.core.errors import ConfigError
from mts.geometry import Pose
from mts.sim.scene_keys import SceneBase
from mts.sim.world import Body, World


@dataclass(frozen=True)
class SceneLayout:
    """One drawn scene: its bodies (in creation order), light and start pose."""

    seed: int
    start: Pose
    bodies: tuple[Body, ...]
    # The trial table's columns for this scene: every leaf's and fruit's pose, as the scene names them.
    columns: dict[str, float]
    # Light keys of pybullet's getCameraImage that this scene sets over the renderer's defaults.
    light: dict[str, Any] = field(default_factory=dict)


def typed_scene(node: Any, key: str = "scene") -> SceneBase:
    """A scene node built as the dataclass its `_target_` names, every key type-checked and checked."""
    scene = typed_node(node, key, SceneBase, "a scene class (a SceneBase dataclass with draw(seed, start_offset))")
    if not callable(getattr(scene, "draw", None)):
        raise ConfigError(f"{key}._target_={node['_target_']!r} is invalid: must name a scene class (a SceneBase "
                          "dataclass with draw(seed, start_offset))")
    return scene


def draw_layout(setting: Setting, seed: int) -> SceneLayout:
    """The layout the setting's scene class draws from a seed, with the setting's start offsets."""
    return setting.scene.draw(seed, setting.start_offset)  # type: ignore[attr-defined]


class Scene:
    """The observation world of one layout, and its ground-truth worlds (built when first asked)."""

    def __init__(self, setting: Setting, layout: SceneLayout) -> None:
        self.camera, self.layout = setting.camera, layout
        self._make = lambda with_occluders: World(setting.camera, setting.renderer, layout.bodies, layout.light,
                                                  with_occluders)
        self._observed = self._make(True)
        self._truth: dict[bool, World] = {}

    def render(self, pose: Pose) -> np.ndarray:
        """RGB image (H, W, 3) uint8 seen from a camera pose."""
        return self._observed.capture(pose, with_mask=False)[0]

    @property
    def observed_world(self) -> World:
        """The world the cameras see (a video draws the arm into it: mts.pipeline.videos)."""
        return self._observed

    def _truth_world(self, with_occluders: bool) -> World:
        if with_occluders not in self._truth:
            self._truth[with_occluders] = self._make(with_occluders)
        return self._truth[with_occluders]

    def render_with_mask(self, pose: Pose, with_leaf: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """RGB image and the simulator's mask of the target fruit (bool), from a ground-truth
        world with its occluders (`with_leaf`) or without them."""
        world = self._truth_world(with_leaf)
        rgb, seg = world.capture(pose, with_mask=True)
        return rgb, seg == world.target_id

    def fruit_pixels(self, pose: Pose, with_leaf: bool = True) -> int:
        """Ground-truth count of target pixels, with the occluders in place or without them."""
        return int(self.render_with_mask(pose, with_leaf)[1].sum())

    def occlusion(self, pose: Pose) -> float:
        """1 - visible / unoccluded target pixels at this pose (1.0 if the target is out of view)."""
        unoccluded = self.fruit_pixels(pose, with_leaf=False)
        if unoccluded == 0:
            return 1.0
        return 1.0 - self.fruit_pixels(pose, with_leaf=True) / unoccluded

    def close(self) -> None:
        for world in (self._observed, *self._truth.values()):
            world.close()
        self._truth.clear()

    def __enter__(self) -> "Scene":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
