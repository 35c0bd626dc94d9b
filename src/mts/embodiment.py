"""What carries the camera: the episode asks its body to move the camera to a commanded pose and
renders from the pose the body reached.

A body is named by `robot._target_` (conf/robot/): a dataclass of this base and its own keys,
built by mts.pipeline.components, with

- `start(pose)`: put the camera at the episode's start (a fresh state: every episode starts alike);
- `reach(pose)`: move it toward the commanded pose; returns the `Reach`;
- `has_mobility` and `mobility(poses)`: m(x) of paper eq. 1 at each of the poses, from the body's
  current state, without moving it (a body with no mobility term returns None).

The servo never sees how a body moves: an arm's kinematics live in the simulator layer
(mts.sim.panda). The floating camera here goes wherever it is told.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from mts.geometry import Pose

# A body's own stop reasons: the commanded pose lies beyond its IK tolerance, with every joint
# inside its limits (unreachable) or with one held at a limit (joint_limit).
UNREACHABLE = "unreachable"
JOINT_LIMIT = "joint_limit"


@dataclass(frozen=True)
class Reach:
    """Where the body took the camera: the pose reached (the cameras render from it), the body's
    state there (its columns of trajectories.csv: joint angles, manipulability, IK residual) and,
    where it could not reach the commanded pose, why (a stop reason, mts.control.stopping)."""

    pose: Pose
    state: dict[str, float] = field(default_factory=dict)
    stop: str | None = None


@dataclass
class Embodiment:
    """The keys every robot file holds; a body class extends it."""

    _target_: str
    has_mobility: ClassVar[bool] = False

    def start(self, pose: Pose) -> Reach:
        return Reach(pose)

    def reach(self, pose: Pose) -> Reach:
        return Reach(pose)

    def mobility(self, poses: list[Pose]) -> np.ndarray | None:
        return None


@dataclass
class FloatingCamera(Embodiment):
    """The camera array on its own, flying free: it reaches every commanded pose exactly."""
