"""A mixture of scenes: training data drawn from more than one scene distribution (for example
the paper's Table 1 and the greenhouse, dataset=randomized)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Annotated, Any

import numpy as np

from mts.core.checks import Each, NonEmpty, require
from mts.sim.scene import SceneLayout, typed_scene
from mts.sim.scene_keys import POSITIVE, SceneBase

# The member choice gets its own stream of the seed: drawn from the seed's own stream, it would be
# the member's first number too (a Table 1 leaf's height would depend on which member was chosen).
CHOICE_STREAM = 1


@dataclass
class SceneMixtureConfig(SceneBase):
    """The keys of a mixture: its member scene nodes and their weights."""

    members: Annotated[dict[str, Any], NonEmpty()]  # name -> a scene node with its own _target_
    weights: Annotated[dict[str, float], Each(POSITIVE)]  # name -> relative weight of the member

    def check(self, key: str) -> None:
        require(set(self.weights) == set(self.members), f"{key}.weights", dict(self.weights),
                f"must give a weight to each member and no other: {sorted(self.members)}")


@dataclass
class SceneMixture(SceneMixtureConfig):
    def built_members(self, key: str) -> dict[str, SceneBase]:
        """The member nodes built as their scene classes, in the order of their names (so the
        draw does not depend on the order the defaults list composed them in)."""
        return {name: typed_scene(self.members[name], f"{key}.members.{name}") for name in sorted(self.members)}

    def check(self, key: str) -> None:
        super().check(key)
        for name, member in self.built_members(key).items():
            require(not isinstance(member, SceneMixtureConfig), f"{key}.members.{name}._target_",
                    self.members[name]["_target_"], "must name a scene, not another mixture")
            require(list(member.start_position) == list(self.start_position), f"{key}.members.{name}.start_position",
                    list(member.start_position), f"must equal {key}.start_position={list(self.start_position)} "
                                                  "(the members share the camera's start)")

    def shows_other_fruit(self) -> bool:
        return any(getattr(m, "shows_other_fruit", lambda: False)() for m in self._scenes.values())

    @cached_property
    def _scenes(self) -> dict[str, SceneBase]:
        return self.built_members("scene")  # checked with the config's own key before any draw

    def member_for(self, seed: int) -> str:
        names = list(self._scenes)
        weights = np.array([self.weights[name] for name in names], dtype=float)
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(CHOICE_STREAM,)))
        return names[int(rng.choice(len(names), p=weights / weights.sum()))]

    def draw(self, seed: int, start_offset: tuple[float, float]) -> SceneLayout:
        """The chosen member's scene for the seed, exactly as that member alone would draw it,
        with the member's index (in the order of the names) as a trial-table column."""
        name = self.member_for(seed)
        layout = self._scenes[name].draw(seed, start_offset)  # type: ignore[attr-defined]
        columns = {**layout.columns, "scene_member": float(list(self._scenes).index(name))}
        return SceneLayout(seed=layout.seed, start=layout.start, bodies=layout.bodies, columns=columns,
                           light=layout.light)
