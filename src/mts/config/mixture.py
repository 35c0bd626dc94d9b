"""The schema of a mixture of scenes (conf/scene/table1_and_greenhouse.yaml, built by
mts.sim.mixture.SceneMixture): each scene seed draws one member scene, by weight, and that member
draws the scene it would give for the seed alone."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from mts.config.checks import positive, require
from mts.config.world import SceneBase


@dataclass
class SceneMixtureConfig(SceneBase):
    members: dict[str, Any]  # name -> a scene node with its own _target_
    weights: dict[str, float]  # name -> relative weight of the member (> 0)

    def check(self, key: str) -> None:
        super().check(key)
        require(len(self.members) > 0, f"{key}.members", dict(self.members), "must name at least one scene")
        require(set(self.weights) == set(self.members), f"{key}.weights", dict(self.weights),
                f"must give a weight to each member and no other: {sorted(self.members)}")
        for name in sorted(self.members):  # the members themselves: built and checked by mts.sim.mixture
            positive(self.weights[name], f"{key}.weights.{name}")
