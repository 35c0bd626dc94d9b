"""A user's own scene, outside `mts`: a bare sweet pepper on its own, no leaf, no plant.

It is a YAML file (conf/scene/lone_fruit.yaml) and this class: a SceneBase dataclass with its
keys, each range a mark on its field, and `draw(seed, start_offset)`."""

from dataclasses import dataclass
from typing import Annotated

import numpy as np

from mts.core.checks import Each, Length, Span, Within
from mts.sim.scene_keys import SceneBase
from mts.sim import meshes
from mts.sim.scene import SceneLayout
from mts.sim.table1 import start_pose
from mts.sim.world import TARGET, Body


@dataclass
class LoneFruit(SceneBase):
    position: Annotated[list[float], Length(3)]
    width: Annotated[list[float], Span(), Each(Within(0, open_low=True))]  # m, [low, high]: each seed draws one

    def draw(self, seed: int, start_offset: tuple[float, float]) -> SceneLayout:
        rng = np.random.default_rng(seed)
        width = float(rng.uniform(*self.width))
        centre = np.asarray(self.position, dtype=float)
        fruit = Body(meshes.sweet_pepper(width, width, 4, 0.05), (0.8, 0.05, 0.05), centre, role=TARGET)
        delta = rng.uniform(start_offset[0], start_offset[1], size=3)
        return SceneLayout(seed=seed, start=start_pose(self.start_position, delta), bodies=(fruit,),
                           columns={"fruit_x": centre[0], "fruit_y": centre[1], "fruit_z": centre[2],
                                    "fruit_width": width})
