"""The keys every scene file holds (SceneBase) and those of the paper's Table 1 scene: the
dataclasses a scene class extends, checked when mts.pipeline.components builds it."""

from __future__ import annotations

import math
from dataclasses import dataclass

from mts.config.checks import interval, positive, require, vector


@dataclass
class FruitConfig:
    position: list[float]
    width: float  # across the shoulders, m
    height: float  # m
    lobes: int
    lobe_depth: float  # relative radial depth of the lobes
    color: list[float]
    stem_color: list[float]
    stalk: bool  # a vertical plant stalk behind the fruit, for a less bare image

    def check(self, key: str) -> None:
        vector(self.position, f"{key}.position")
        positive(self.width, f"{key}.width")
        positive(self.height, f"{key}.height")
        require(self.lobes >= 0, f"{key}.lobes", self.lobes, "must be >= 0")
        require(0 <= self.lobe_depth < 0.5, f"{key}.lobe_depth", self.lobe_depth, "must lie in [0, 0.5)")
        vector(self.color, f"{key}.color")
        vector(self.stem_color, f"{key}.stem_color")


@dataclass
class LeafPlacement:
    """Where a leaf hangs in front of the fruit: paper Table 1's reference and ranges."""

    reference_position: list[float]
    vertical_offset: list[float]
    horizontal_offset: list[float]
    angle_offset: list[float]

    def check(self, key: str) -> None:
        vector(self.reference_position, f"{key}.reference_position")
        interval(self.vertical_offset, f"{key}.vertical_offset")
        interval(self.horizontal_offset, f"{key}.horizontal_offset")
        interval(self.angle_offset, f"{key}.angle_offset", -math.pi, math.pi)


@dataclass
class LeafConfig(LeafPlacement):
    length: float  # blade length, m
    width: float  # blade width, m
    cup: float  # how far the blade edges rise above the midrib, m
    color: list[float]

    def check(self, key: str) -> None:
        super().check(key)
        positive(self.length, f"{key}.length")
        positive(self.width, f"{key}.width")
        require(self.cup >= 0, f"{key}.cup", self.cup, "must be >= 0")
        vector(self.color, f"{key}.color")


@dataclass
class SceneBase:
    """What every scene file holds. `_target_` names the scene's class: a dataclass of these
    fields and its own, with `check(key)` and `draw(seed, start_offset)` (mts.sim.scene, "the scene protocol")."""

    _target_: str
    start_position: list[float]
    # Uniform offset added to each start coordinate (paper Series 2 uses [-0.05, 0.05]).
    start_offset: list[float]

    def check(self, key: str) -> None:
        vector(self.start_position, f"{key}.start_position")
        interval(self.start_offset, f"{key}.start_offset")


@dataclass
class SceneConfig(SceneBase):
    """The scene of paper Table 1: one fruit and one leaf in a white world."""

    fruit: FruitConfig
    leaf: LeafConfig

    def check(self, key: str) -> None:
        self.fruit.check(f"{key}.fruit")
        self.leaf.check(f"{key}.leaf")
        super().check(key)
