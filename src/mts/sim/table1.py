"""The scene of paper Table 1: a sweet pepper (with its stem and a plant stalk) behind one
randomly placed leaf, in a white world under the renderer's light."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mts.config.world import SceneConfig
from mts.geometry import Pose, look_along, rotvec_to_matrix
from mts.sim import meshes
from mts.sim.scene import SceneLayout
from mts.sim.world import OCCLUDER, PLANT, TARGET, Body

# The blade's local frame (length x, width y, normal z) mapped to world (y, z, x): the leaf faces
# the camera, which looks along world +x; the random angle then turns it about world x.
LEAF_BASE = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def start_pose(start_position: list[float], delta: np.ndarray) -> Pose:
    """The end effector's start: looking along world +x from the offset start position."""
    return Pose(rotation=look_along(np.array([1.0, 0.0, 0.0])),
                position=np.asarray(start_position, dtype=float) + delta)


def fruit_bodies(centre: np.ndarray, width: float, height: float, lobes: int, lobe_depth: float,
                 color: list[float], stem_color: list[float], role: str) -> list[Body]:
    """A sweet pepper and its stem, which rises from the dimple on top, bending back towards the plant."""
    stem_base = centre + np.array([0.0, 0.0, 0.36 * height])
    return [Body(meshes.sweet_pepper(width, height, lobes, lobe_depth), tuple(color), centre, role=role),
            Body(meshes.cylinder(0.006, 0.035), tuple(stem_color), stem_base,
                 rotvec_to_matrix(np.array([0.0, 0.35, 0.0])), role=PLANT if role == TARGET else role)]


@dataclass
class Table1Scene(SceneConfig):
    def draw(self, seed: int) -> SceneLayout:
        """The leaf pose and the start pose of one scene (paper Table 1 ranges).

        The draw order is fixed and the start offset is always drawn, so a scene seed gives the
        same leaf whatever the start-offset range (Series 1 and 2 share leaf poses for a seed).
        """
        rng = np.random.default_rng(seed)
        leaf, fruit = self.leaf, self.fruit
        dz = rng.uniform(*leaf.vertical_offset)
        dy = rng.uniform(*leaf.horizontal_offset)
        angle = float(rng.uniform(*leaf.angle_offset))
        start_delta = rng.uniform(self.start_offset[0], self.start_offset[1], size=3)
        leaf_position = np.asarray(leaf.reference_position, dtype=float) + np.array([0.0, dy, dz])
        centre = np.asarray(fruit.position, dtype=float)
        bodies = fruit_bodies(centre, fruit.width, fruit.height, fruit.lobes, fruit.lobe_depth, fruit.color,
                              fruit.stem_color, TARGET)
        if fruit.stalk:
            bodies.append(Body(meshes.cylinder(0.009, 0.8), tuple(fruit.stem_color),
                               centre + np.array([0.07, 0.0, -0.35])))
        bodies.append(Body(meshes.leaf_blade(leaf.length, leaf.width, leaf.cup), tuple(leaf.color), leaf_position,
                           rotvec_to_matrix(np.array([angle, 0.0, 0.0])) @ LEAF_BASE, role=OCCLUDER))
        columns = {"leaf_x": leaf_position[0], "leaf_y": leaf_position[1], "leaf_z": leaf_position[2],
                   "leaf_angle": angle, "fruit_x": fruit.position[0], "fruit_y": fruit.position[1],
                   "fruit_z": fruit.position[2]}
        return SceneLayout(seed=seed, start=start_pose(self.start_position, start_delta), bodies=tuple(bodies),
                           columns=columns)
