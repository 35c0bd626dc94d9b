"""The keys of the scenes beyond Table 1: the greenhouse, a procedural sweet-pepper plant whose
every range lives in conf/scene/greenhouse.yaml (mts.sim.greenhouse.GreenhouseScene), and Table
1 with more in it (conf/scene/table1_plus.yaml, mts.sim.table1.Table1Plus)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated

from mts.config.checks import Length, Span, check_group, interval, positive, require, unit_interval, vector
from mts.sim.scene_keys import LeafConfig, LeafPlacement, SceneBase, SceneConfig


def colour_range(low: list[float], high: list[float], key: str) -> None:
    vector(low, f"{key}.color_low")
    vector(high, f"{key}.color_high")
    require(all(0 <= a <= b <= 1 for a, b in zip(low, high)), f"{key}.color_high", list(high),
            f"each channel must lie in [{key}.color_low, 1] (color_low {list(low)})")


@dataclass
class FruitKind:
    width: Annotated[list[float], Span(0.02, 0.2)]  # m, across the shoulders
    height_ratio: Annotated[list[float], Span(0.5, 2.0)]  # height / width
    lobes: Annotated[list[int], Span(0, 8)]  # [low, high], inclusive
    lobe_depth: Annotated[list[float], Span(0.0, 0.49)]  # relative radial depth of the lobes
    color_low: list[float]  # RGB in [0, 1]; each channel drawn in [low, high]
    color_high: list[float]
    stem_color: Annotated[list[float], Length(3)]

    def check(self, key: str) -> None:
        colour_range(self.color_low, self.color_high, key)


@dataclass
class LeafKind:
    length: Annotated[list[float], Span(0.01, 0.5)]  # m, blade length
    width_ratio: Annotated[list[float], Span(0.1, 1.5)]  # blade width / length
    cup: Annotated[list[float], Span(0.0, 0.05)]  # m, rise of the blade edges above the midrib
    petiole: Annotated[list[float], Span(0.0, 0.3)]  # m, stalk from the stem to the blade
    droop: Annotated[list[float], Span(-math.pi / 2, math.pi / 2)]  # rad below the horizontal
    color_low: list[float]
    color_high: list[float]

    def check(self, key: str) -> None:
        colour_range(self.color_low, self.color_high, key)


@dataclass
class NeighboursConfig:
    count: list[int]  # [low, high], inclusive
    distance: list[float]  # m, centre to centre across the view (world y-z)
    depth: list[float]  # m, along the viewing axis (+: behind the target)

    def check(self, key: str, widest: float) -> None:
        interval(self.count, f"{key}.count", 0, 8)
        interval(self.distance, f"{key}.distance", 0.0, 1.0)
        require(self.distance[0] >= widest, f"{key}.distance", list(self.distance),
                f"low must be >= {widest:g} m, the widest two fruit side by side, or a neighbouring fruit "
                "could lie inside the target")
        interval(self.depth, f"{key}.depth", -0.2, 0.2)


@dataclass
class StemConfig:
    offset: float  # m, behind the target along the viewing axis
    radius: float  # m
    bottom: float  # m, world z
    top: float
    color: list[float]

    def check(self, key: str) -> None:
        positive(self.radius, f"{key}.radius")
        require(self.top > self.bottom, f"{key}.top", self.top, f"must exceed {key}.bottom")
        vector(self.color, f"{key}.color")


@dataclass
class LightRanges:
    azimuth: list[float]  # rad about world z; 0: the light comes from behind the camera
    elevation: list[float]  # rad above the horizontal
    diffuse: list[float]  # pybullet's lightDiffuseCoeff: the light's intensity
    ambient: list[float]

    def check(self, key: str) -> None:
        interval(self.azimuth, f"{key}.azimuth", -math.pi, math.pi)
        interval(self.elevation, f"{key}.elevation", -math.pi / 2, math.pi / 2)
        interval(self.diffuse, f"{key}.diffuse", 0.0, 1.0)
        interval(self.ambient, f"{key}.ambient", 0.0, 1.0)


@dataclass
class BackdropConfig:
    distance: float  # m, world x of the greenhouse wall behind the plant (inside camera.far)
    variants: int  # distinct generated wall textures; each scene draws one

    def check(self, key: str) -> None:
        positive(self.distance, f"{key}.distance")
        require(1 <= self.variants <= 64, f"{key}.variants", self.variants, "must lie in [1, 64]")


@dataclass
class GreenhouseConfig(SceneBase):
    target_position: list[float]  # m, centre of the target fruit
    fruit: list[FruitKind]  # the kinds the target and each neighbour draw from
    neighbours: NeighboursConfig
    stem: StemConfig
    leaf_count: list[int]  # [low, high] leaves on the plant, the occluding one included
    leaves: list[LeafKind]  # the kinds each leaf draws from
    occluder: LeafPlacement  # the blade that hangs in front of the target, with Table 1's ranges
    light: LightRanges
    backdrop: BackdropConfig

    def shows_other_fruit(self) -> bool:
        """Whether a start may see red fruit besides the target (the target rule must follow it)."""
        return self.neighbours.count[1] > 0

    def check(self, key: str) -> None:
        super().check(key)
        vector(self.target_position, f"{key}.target_position")
        require(len(self.fruit) >= 1, f"{key}.fruit", self.fruit, "must hold at least one fruit kind")
        for i, kind in enumerate(self.fruit):
            check_group(kind, f"{key}.fruit.{i}")
        require(len(self.leaves) >= 1, f"{key}.leaves", self.leaves, "must hold at least one leaf kind")
        for i, kind in enumerate(self.leaves):
            check_group(kind, f"{key}.leaves.{i}")
        self.neighbours.check(f"{key}.neighbours", max(kind.width[1] for kind in self.fruit))
        self.stem.check(f"{key}.stem")
        interval(self.leaf_count, f"{key}.leaf_count", 1, 40)
        self.occluder.check(f"{key}.occluder")
        self.light.check(f"{key}.light")
        self.backdrop.check(f"{key}.backdrop")


@dataclass
class LightConfig:
    direction: list[float]  # pybullet's lightDirection
    diffuse: float  # intensity
    ambient: float

    def check(self, key: str) -> None:
        vector(self.direction, f"{key}.direction")
        unit_interval(self.diffuse, f"{key}.diffuse")
        unit_interval(self.ambient, f"{key}.ambient")


@dataclass
class Table1PlusConfig(SceneConfig):
    extra_leaves: list[LeafConfig]  # more occluding leaves, each drawn with its own Table 1 ranges
    neighbours: NeighboursConfig  # fruit like the target beside it (count [0, 0]: none)
    light: LightConfig | None  # None: the renderer's

    def check(self, key: str) -> None:
        super().check(key)
        for i, leaf in enumerate(self.extra_leaves):
            leaf.check(f"{key}.extra_leaves.{i}")
        self.neighbours.check(f"{key}.neighbours", self.fruit.width)
        if self.light is not None:
            self.light.check(f"{key}.light")
