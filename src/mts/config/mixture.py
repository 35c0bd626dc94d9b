"""The schema of a mixture of scenes (conf/scene/table1_and_greenhouse.yaml, built by
mts.sim.mixture.SceneMixture): each scene seed draws one member scene, by weight, and that member
draws the scene it would give for the seed alone."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from mts.config.checks import positive, require
from mts.config.world import SceneBase, typed_scene


@dataclass
class SceneMixtureConfig(SceneBase):
    members: dict[str, Any]  # name -> a scene node with its own _target_
    weights: dict[str, float]  # name -> relative weight of the member (> 0)

    def shows_other_fruit(self) -> bool:
        return any(getattr(m, "shows_other_fruit", lambda: False)() for m in self.built_members("scene").values())

    def built_members(self, key: str) -> dict[str, SceneBase]:
        """The member nodes built as their scene classes, in the order of their names (so the
        draw does not depend on the order the defaults list composed them in)."""
        return {name: typed_scene(self.members[name], f"{key}.members.{name}") for name in sorted(self.members)}

    def check(self, key: str) -> None:
        super().check(key)
        require(len(self.members) > 0, f"{key}.members", dict(self.members), "must name at least one scene")
        require(set(self.weights) == set(self.members), f"{key}.weights", dict(self.weights),
                f"must give a weight to each member and no other: {sorted(self.members)}")
        for name, member in self.built_members(key).items():
            require(not isinstance(member, SceneMixtureConfig), f"{key}.members.{name}._target_",
                    self.members[name]["_target_"], "must name a scene, not another mixture")
            member.check(f"{key}.members.{name}")
            require(list(member.start_position) == list(self.start_position), f"{key}.members.{name}.start_position",
                    list(member.start_position), f"must equal {key}.start_position={list(self.start_position)} "
                                                  "(the members share the camera's start)")
            positive(self.weights[name], f"{key}.weights.{name}")
