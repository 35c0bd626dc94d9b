"""The scene of paper Table 1: a sweet pepper (with its stem and a plant stalk) behind one
randomly placed leaf, in a white world under the renderer's light."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mts.sim.greenhouse_keys import Table1PlusConfig
from mts.sim.scene_keys import LeafConfig, SceneConfig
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


def leaf_body(leaf: LeafConfig, rng: np.random.Generator) -> tuple[Body, float]:
    """A leaf placed with its Table 1 ranges (height, sideways offset, angle about the viewing axis)."""
    dz = rng.uniform(*leaf.vertical_offset)
    dy = rng.uniform(*leaf.horizontal_offset)
    angle = float(rng.uniform(*leaf.angle_offset))
    position = np.asarray(leaf.reference_position, dtype=float) + np.array([0.0, dy, dz])
    return Body(meshes.leaf_blade(leaf.length, leaf.width, leaf.cup), tuple(leaf.color), position,
                rotvec_to_matrix(np.array([angle, 0.0, 0.0])) @ LEAF_BASE, role=OCCLUDER), angle


@dataclass
class Table1Scene(SceneConfig):
    def draw(self, seed: int, start_offset: tuple[float, float]) -> SceneLayout:
        return self.draw_from(np.random.default_rng(seed), seed, start_offset)

    def draw_from(self, rng: np.random.Generator, seed: int, start_offset: tuple[float, float]) -> SceneLayout:
        """The leaf pose and the start pose of one scene (paper Table 1 ranges).

        The draw order is fixed and the start offset is always drawn, so a scene seed gives the
        same leaf whatever the start-offset range (Series 1 and 2 share leaf poses for a seed).
        """
        fruit = self.fruit
        leaf, angle = leaf_body(self.leaf, rng)
        start_delta = rng.uniform(start_offset[0], start_offset[1], size=3)
        leaf_position = leaf.position
        centre = np.asarray(fruit.position, dtype=float)
        bodies = fruit_bodies(centre, fruit.width, fruit.height, fruit.lobes, fruit.lobe_depth, fruit.color,
                              fruit.stem_color, TARGET)
        if fruit.stalk:
            bodies.append(Body(meshes.cylinder(0.009, 0.8), tuple(fruit.stem_color),
                               centre + np.array([0.07, 0.0, -0.35])))
        bodies.append(leaf)
        columns = {"leaf_x": leaf_position[0], "leaf_y": leaf_position[1], "leaf_z": leaf_position[2],
                   "leaf_angle": angle, "fruit_x": fruit.position[0], "fruit_y": fruit.position[1],
                   "fruit_z": fruit.position[2]}
        return SceneLayout(seed=seed, start=start_pose(self.start_position, start_delta), bodies=tuple(bodies),
                           columns=columns)


@dataclass
class Table1Plus(Table1PlusConfig, Table1Scene):
    """Table 1 with more in it: its scene for the seed (the same draws first), then more occluding
    leaves, neighbouring fruit like the target, and a light of its own."""

    def draw(self, seed: int, start_offset: tuple[float, float]) -> SceneLayout:
        rng = np.random.default_rng(seed)
        base = self.draw_from(rng, seed, start_offset)
        bodies, columns = list(base.bodies), dict(base.columns)
        for i, leaf_cfg in enumerate(self.extra_leaves, start=2):
            leaf, angle = leaf_body(leaf_cfg, rng)
            bodies.append(leaf)
            columns.update({f"leaf_{i}_x": leaf.position[0], f"leaf_{i}_y": leaf.position[1],
                            f"leaf_{i}_z": leaf.position[2], f"leaf_{i}_angle": angle})
        target, fruit = np.asarray(self.fruit.position, dtype=float), self.fruit
        near = self.neighbours
        placed = [target]
        for j in range(1, int(rng.integers(near.count[0], near.count[1] + 1)) + 1):
            for _ in range(20):  # a fixed number of tries keeps the draw order fixed
                r, theta = rng.uniform(*near.distance), rng.uniform(0.0, 2 * np.pi)
                centre = target + np.array([rng.uniform(*near.depth), r * np.cos(theta), r * np.sin(theta)])
                if all(np.linalg.norm(centre - c) >= near.distance[0] for c in placed):
                    break
            else:
                continue
            placed.append(centre)
            bodies += fruit_bodies(centre, fruit.width, fruit.height, fruit.lobes, fruit.lobe_depth, fruit.color,
                                   fruit.stem_color, OCCLUDER)
            columns.update({f"neighbour_{j}_{k}": v for k, v in zip("xyz", centre)})
        light = {}
        if self.light is not None:
            light = {"lightDirection": list(self.light.direction), "lightDiffuseCoeff": self.light.diffuse,
                     "lightAmbientCoeff": self.light.ambient}
        return SceneLayout(seed=seed, start=base.start, bodies=tuple(bodies), columns=columns, light=light)
