"""The keys every scene file holds (SceneBase) and those of the paper's Table 1 scene: the
dataclasses a scene class extends, checked when mts.pipeline.components builds it."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated

from mts.core.checks import Length, Span, Within

POINT = Length(3)  # a position or an RGB colour
POSITIVE = Within(0, open_low=True)


@dataclass
class FruitConfig:
    position: Annotated[list[float], POINT]
    width: Annotated[float, POSITIVE]  # across the shoulders, m
    height: Annotated[float, POSITIVE]  # m
    lobes: Annotated[int, Within(0, integer=True)]
    lobe_depth: Annotated[float, Within(0, 0.5, open_high=True)]  # relative radial depth of the lobes
    color: Annotated[list[float], POINT]
    stem_color: Annotated[list[float], POINT]
    stalk: bool  # a vertical plant stalk behind the fruit, for a less bare image


@dataclass
class LeafPlacement:
    """Where a leaf hangs in front of the fruit: paper Table 1's reference and ranges."""

    reference_position: Annotated[list[float], POINT]
    vertical_offset: Annotated[list[float], Span()]
    horizontal_offset: Annotated[list[float], Span()]
    angle_offset: Annotated[list[float], Span(-math.pi, math.pi)]


@dataclass
class LeafConfig(LeafPlacement):
    length: Annotated[float, POSITIVE]  # blade length, m
    width: Annotated[float, POSITIVE]  # blade width, m
    cup: Annotated[float, Within(0)]  # how far the blade edges rise above the midrib, m
    color: Annotated[list[float], POINT]


@dataclass
class SceneBase:
    """What every scene file holds. `_target_` names the scene's class: a dataclass of these
    fields and its own (each range a mark on its field, rules across fields in `check(key)`), with
    `draw(seed, start_offset)` (mts.sim.scene, "the scene protocol")."""

    _target_: str
    start_position: Annotated[list[float], POINT]
    # Uniform offset added to each start coordinate (paper Series 2 uses [-0.05, 0.05]).
    start_offset: Annotated[list[float], Span()]


@dataclass
class SceneConfig(SceneBase):
    """The scene of paper Table 1: one fruit and one leaf in a white world."""

    fruit: FruitConfig
    leaf: LeafConfig
