"""The keys of the scenes beyond Table 1: the greenhouse, a procedural sweet-pepper plant whose
every range lives in conf/scene/greenhouse.yaml (mts.sim.greenhouse.GreenhouseScene), and Table
1 with more in it (conf/scene/table1_plus.yaml, mts.sim.table1.Table1Plus)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated

from mts.core.checks import Length, NonEmpty, Span, Within, require
from mts.sim.scene_keys import POINT, POSITIVE, LeafConfig, LeafPlacement, SceneBase, SceneConfig


def colour_range(low: list[float], high: list[float], key: str) -> None:
    require(all(0 <= a <= b <= 1 for a, b in zip(low, high)), f"{key}.color_high", list(high),
            f"each channel must lie in [{key}.color_low, 1] (color_low {list(low)})")


@dataclass
class FruitKind:
    width: Annotated[list[float], Span(0.02, 0.2)]  # m, across the shoulders
    height_ratio: Annotated[list[float], Span(0.5, 2.0)]  # height / width
    lobes: Annotated[list[int], Span(0, 8)]  # [low, high], inclusive
    lobe_depth: Annotated[list[float], Span(0.0, 0.49)]  # relative radial depth of the lobes
    color_low: Annotated[list[float], POINT]  # RGB in [0, 1]; each channel drawn in [low, high]
    color_high: Annotated[list[float], POINT]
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
    color_low: Annotated[list[float], POINT]
    color_high: Annotated[list[float], POINT]

    def check(self, key: str) -> None:
        colour_range(self.color_low, self.color_high, key)


@dataclass
class NeighboursConfig:
    count: Annotated[list[int], Span(0, 8)]  # [low, high], inclusive
    distance: Annotated[list[float], Span(0.0, 1.0)]  # m, centre to centre across the view (world y-z)
    depth: Annotated[list[float], Span(-0.2, 0.2)]  # m, along the viewing axis (+: behind the target)

    def clear_of(self, widest: float, key: str) -> None:
        """No neighbour can lie inside the target: `widest` is the widest fruit's width."""
        require(self.distance[0] >= widest, f"{key}.distance", list(self.distance),
                f"low must be >= {widest:g} m, the widest two fruit side by side, or a neighbouring fruit "
                "could lie inside the target")


@dataclass
class StemConfig:
    offset: float  # m, behind the target along the viewing axis
    radius: Annotated[float, POSITIVE]  # m
    bottom: float  # m, world z
    top: float
    color: Annotated[list[float], POINT]

    def check(self, key: str) -> None:
        require(self.top > self.bottom, f"{key}.top", self.top, f"must exceed {key}.bottom")


@dataclass
class LightRanges:
    azimuth: Annotated[list[float], Span(-math.pi, math.pi)]  # rad about world z; 0: from behind the camera
    elevation: Annotated[list[float], Span(-math.pi / 2, math.pi / 2)]  # rad above the horizontal
    diffuse: Annotated[list[float], Span(0.0, 1.0)]  # pybullet's lightDiffuseCoeff: the light's intensity
    ambient: Annotated[list[float], Span(0.0, 1.0)]


@dataclass
class BackdropConfig:
    distance: Annotated[float, POSITIVE]  # m, world x of the greenhouse wall behind the plant (inside camera.far)
    variants: Annotated[int, Within(1, 64, integer=True)]  # distinct generated wall textures; each scene draws one


@dataclass
class GreenhouseConfig(SceneBase):
    target_position: Annotated[list[float], POINT]  # m, centre of the target fruit
    fruit: Annotated[list[FruitKind], NonEmpty()]  # the kinds the target and each neighbour draw from
    neighbours: NeighboursConfig
    stem: StemConfig
    leaf_count: Annotated[list[int], Span(1, 40)]  # [low, high] leaves on the plant, the occluding one included
    leaves: Annotated[list[LeafKind], NonEmpty()]  # the kinds each leaf draws from
    occluder: LeafPlacement  # the blade that hangs in front of the target, with Table 1's ranges
    light: LightRanges
    backdrop: BackdropConfig

    def shows_other_fruit(self) -> bool:
        """Whether a start may see red fruit besides the target (the target rule must follow it)."""
        return self.neighbours.count[1] > 0

    def check(self, key: str) -> None:
        self.neighbours.clear_of(max(kind.width[1] for kind in self.fruit), f"{key}.neighbours")


@dataclass
class LightConfig:
    direction: Annotated[list[float], POINT]  # pybullet's lightDirection
    diffuse: Annotated[float, Within(0, 1)]  # intensity
    ambient: Annotated[float, Within(0, 1)]


@dataclass
class Table1PlusConfig(SceneConfig):
    extra_leaves: list[LeafConfig]  # more occluding leaves, each drawn with its own Table 1 ranges
    neighbours: NeighboursConfig  # fruit like the target beside it (count [0, 0]: none)
    light: LightConfig | None  # None: the renderer's

    def check(self, key: str) -> None:
        self.neighbours.clear_of(self.fruit.width, f"{key}.neighbours")
