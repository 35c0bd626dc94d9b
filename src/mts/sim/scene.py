"""The simulated scene: a sweet pepper behind a randomly placed leaf, rendered by pybullet.

The camera images come from one world that does nothing else. Ground truth ("how many fruit
pixels at this pose, with and without the leaf") comes from two worlds of its own, one with the
leaf and one without, so that no observation depends on a ground-truth query and no leaf is
ever moved. All randomness comes from the scene seed through an explicit numpy Generator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mts.config.schema import CameraConfig, RendererConfig, SceneConfig
from mts.geometry import Pose, look_along
from mts.sim.world import World


@dataclass(frozen=True)
class SceneLayout:
    """Everything random about one scene, drawn from its seed."""

    seed: int
    leaf_position: np.ndarray
    leaf_angle: float  # rotation of the blade about the world x axis (the viewing axis), rad
    start: Pose


def draw_layout(cfg: SceneConfig, seed: int) -> SceneLayout:
    """Draw the leaf pose and the start pose of one scene (paper Table 1 ranges).

    The draw order is fixed and the start offset is always drawn, so a scene seed gives the same
    leaf whatever the start-offset range (Series 1 and 2 share leaf poses for a seed).
    """
    rng = np.random.default_rng(seed)
    leaf = cfg.leaf
    dz = rng.uniform(*leaf.vertical_offset)
    dy = rng.uniform(*leaf.horizontal_offset)
    angle = rng.uniform(*leaf.angle_offset)
    start_delta = rng.uniform(cfg.start_offset[0], cfg.start_offset[1], size=3)
    leaf_position = np.asarray(leaf.reference_position, dtype=float) + np.array([0.0, dy, dz])
    start = Pose(rotation=look_along(np.array([1.0, 0.0, 0.0])),
                 position=np.asarray(cfg.start_position, dtype=float) + start_delta)
    return SceneLayout(seed=seed, leaf_position=leaf_position, leaf_angle=float(angle), start=start)


class Scene:
    """The observation world of one layout, and its ground-truth worlds (built when first asked)."""

    def __init__(self, scene: SceneConfig, camera: CameraConfig, renderer: RendererConfig,
                 layout: SceneLayout) -> None:
        self.cfg, self.camera, self.layout = scene, camera, layout
        self._make = lambda with_leaf: World(scene, camera, renderer, layout.leaf_position, layout.leaf_angle,
                                             with_leaf)
        self._observed = self._make(True)
        self._truth: dict[bool, World] = {}

    def render(self, pose: Pose) -> np.ndarray:
        """RGB image (H, W, 3) uint8 seen from a camera pose."""
        return self._observed.capture(pose, with_mask=False)[0]

    def _truth_world(self, with_leaf: bool) -> World:
        if with_leaf not in self._truth:
            self._truth[with_leaf] = self._make(with_leaf)
        return self._truth[with_leaf]

    def render_with_mask(self, pose: Pose, with_leaf: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """RGB image and the simulator's fruit mask (bool), from a ground-truth world."""
        world = self._truth_world(with_leaf)
        rgb, seg = world.capture(pose, with_mask=True)
        return rgb, seg == world.fruit_id

    def fruit_pixels(self, pose: Pose, with_leaf: bool = True) -> int:
        """Ground-truth count of fruit pixels, with the leaf in place or without it."""
        return int(self.render_with_mask(pose, with_leaf)[1].sum())

    def occlusion(self, pose: Pose) -> float:
        """1 - visible / unoccluded fruit pixels at this pose (1.0 if the fruit is out of view)."""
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
