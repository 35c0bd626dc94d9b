"""A Franka Panda carrying the camera array: pybullet's `franka_panda/panda.urdf`, the array on a
fixed camera link ahead of the hand.

The arm is kinematic, in a pybullet world of its own (it is not drawn in the scene's views: the
cameras look ahead of the fingertips, away from the arm). Each commanded camera pose is solved by
damped least squares from the arm's current joints, within the joint limits, and the cameras
render from the pose that forward kinematics gives for the solution. m(x) is Yoshikawa's
manipulability sqrt(det(J Jᵀ)) of the camera link's 6 x 7 Jacobian, divided by its value at the
arm's home joints (1: as mobile as at home).

pybullet facts this rests on: its IK and Jacobian calls take one entry per movable joint (nine,
the fingers included); `calculateJacobian`'s local position is in the link's frame; and
`getLinkState(..., computeForwardKinematics=True)[4:6]` is the link frame ([0:2] is the centre of
mass, 4 cm off for the hand). pybullet computes in single precision, so its positions carry
about 1e-7 m of rounding.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Annotated, ClassVar

import numpy as np

from mts.embodiment import JOINT_LIMIT, UNREACHABLE, Embodiment, Reach
from mts.core.checks import Length, Within
from mts.geometry import Pose, quaternion_xyzw_to_matrix
from mts.sim.world import pb, BulletClient, _quiet_c_output

ARM_JOINTS = 7
LIMIT_MARGIN = 1e-6  # rad: a joint this close to a limit is held there
CONVERGED_M, CONVERGED_RAD = 1e-5, 1e-4  # the solver stops here, well inside any tolerance


def rotation_vector(rotation: np.ndarray) -> np.ndarray:
    """The rotation vector (axis times angle) of a rotation matrix."""
    angle = float(np.arccos(np.clip((np.trace(rotation) - 1.0) / 2.0, -1.0, 1.0)))
    if angle < 1e-12:
        return np.zeros(3)
    axis = np.array([rotation[2, 1] - rotation[1, 2], rotation[0, 2] - rotation[2, 0], rotation[1, 0] - rotation[0, 1]])
    if np.pi - angle < 1e-6:  # the formula's sine vanishes: take the axis from the symmetric part
        _, v = np.linalg.eigh((rotation + rotation.T) / 2.0)
        return v[:, -1] * angle
    return axis * angle / (2.0 * np.sin(angle))


def pose_error(target: Pose, reached: Pose) -> tuple[float, float]:
    """(metres, degrees) between two camera poses."""
    turn = rotation_vector(target.rotation @ reached.rotation.T)
    return float(np.linalg.norm(target.position - reached.position)), float(np.degrees(np.linalg.norm(turn)))


@dataclass
class Panda(Embodiment):
    urdf: str  # in pybullet's data package
    hand_link: str  # the link the camera link is fixed to
    base_position: Annotated[list[float], Length(3)]  # m, world; the base is upright
    # rad, the 7 arm joints the solver starts every episode from: near the Table 1 start
    home_joints: Annotated[list[float], Length(ARM_JOINTS)]
    camera_offset: Annotated[list[float], Length(3)]  # m, the camera link's origin in the hand's frame
    ik_tolerance_mm: Annotated[float, Within(0, open_low=True)]  # a reached pose farther off: unreachable
    ik_tolerance_deg: Annotated[float, Within(0, open_low=True)]
    ik_iterations: Annotated[int, Within(1, 10000, integer=True)]  # damped least-squares steps per pose
    ik_damping: Annotated[float, Within(0, 1, open_low=True)]  # lambda of the damped least squares
    # share of the way back to the home joints each solver step takes in the null space (0: none)
    ik_home_gain: Annotated[float, Within(0, 1)]
    has_mobility: ClassVar[bool] = True

    @cached_property
    def _arm(self) -> "_Arm":
        return _Arm(self)

    def start(self, pose: Pose) -> Reach:
        self._arm.joints = self._arm.home.copy()
        return self.reach(pose)

    def reach(self, pose: Pose) -> Reach:
        arm = self._arm
        joints = arm.solve(pose, arm.joints)
        reached = arm.camera_pose(joints)
        metres, degrees = pose_error(pose, reached)
        stop = None
        if metres * 1e3 > self.ik_tolerance_mm or degrees > self.ik_tolerance_deg:
            stop = JOINT_LIMIT if arm.at_limit(joints) else UNREACHABLE
        else:
            arm.joints = joints
        state = {**{f"q{i + 1}": float(q) for i, q in enumerate(joints[:ARM_JOINTS])},
                 "manipulability": arm.manipulability(joints), "ik_residual_mm": metres * 1e3,
                 "ik_residual_deg": degrees}
        return Reach(reached if stop is None else arm.camera_pose(arm.joints), state, stop)

    def mobility(self, poses: list[Pose]) -> np.ndarray:
        arm = self._arm
        return np.array([arm.manipulability(arm.solve(p, arm.joints)) for p in poses])

    def draw_into(self, client: BulletClient) -> int:
        """The arm as a body of another pybullet world (a video's), at the home joints."""
        import pybullet_data

        body = client.loadURDF(f"{pybullet_data.getDataPath()}/{self.urdf}", basePosition=self.base_position,
                               useFixedBase=True)
        self.pose_drawn(client, body, self._arm.home[:ARM_JOINTS])
        return body

    def pose_drawn(self, client: BulletClient, body: int, arm_joints: np.ndarray) -> None:
        for j, q in zip(self._arm.movable, arm_joints):
            client.resetJointState(body, j, float(q))

    def check_reaches(self, poses: list[Pose], key: str) -> None:
        """Each pose within the IK tolerance from the home joints, or a one-line ConfigError."""
        from mts.core.errors import ConfigError

        for pose in poses:
            reached = self.start(pose)
            if reached.stop is not None:
                raise ConfigError(
                    f"{key}.base_position={list(self.base_position)} is invalid: the start "
                    f"{np.round(pose.position, 3).tolist()} is out of the arm's reach ({reached.stop}: "
                    f"{reached.state['ik_residual_mm']:.1f} mm, {reached.state['ik_residual_deg']:.1f} deg off)")


class _Arm:
    """The Panda's pybullet world: its joints, forward kinematics, Jacobian and IK solver."""

    def __init__(self, panda: Panda) -> None:
        import pybullet_data

        with _quiet_c_output(1):
            self.client = BulletClient(connection_mode=pb.DIRECT)
        self.body = self.client.loadURDF(f"{pybullet_data.getDataPath()}/{panda.urdf}",
                                         basePosition=panda.base_position, useFixedBase=True)
        infos = [self.client.getJointInfo(self.body, j) for j in range(self.client.getNumJoints(self.body))]
        self.movable = [i[0] for i in infos if i[2] != pb.JOINT_FIXED]  # the 7 arm joints, then the fingers
        self.link = next(i[0] for i in infos if i[12].decode() == panda.hand_link)
        self.lower = np.array([infos[j][8] for j in self.movable[:ARM_JOINTS]])
        self.upper = np.array([infos[j][9] for j in self.movable[:ARM_JOINTS]])
        self.offset = np.asarray(panda.camera_offset, dtype=float)
        self.iterations, self.damping, self.home_gain = panda.ik_iterations, panda.ik_damping, panda.ik_home_gain
        self.home = np.zeros(len(self.movable))
        self.home[:ARM_JOINTS] = panda.home_joints
        self.joints = self.home.copy()
        self.home_manipulability = self._yoshikawa(self.jacobian(self.home))

    def _set(self, joints: np.ndarray) -> None:
        for j, q in zip(self.movable, joints):
            self.client.resetJointState(self.body, j, float(q))

    def camera_pose(self, joints: np.ndarray) -> Pose:
        self._set(joints)
        state = self.client.getLinkState(self.body, self.link, computeForwardKinematics=True)
        rotation = quaternion_xyzw_to_matrix(np.array(state[5]))
        return Pose(rotation=rotation, position=np.array(state[4]) + rotation @ self.offset)

    def jacobian(self, joints: np.ndarray) -> np.ndarray:
        """The camera link's 6 x 7 Jacobian (linear rows, then angular) at `joints`."""
        self._set(joints)
        return self._jacobian_at(joints)

    def _jacobian_at(self, joints: np.ndarray) -> np.ndarray:
        """The Jacobian at `joints`, the arm already set to them."""
        zeros = [0.0] * len(self.movable)
        linear, angular = self.client.calculateJacobian(self.body, self.link, list(self.offset),
                                                        [float(q) for q in joints], zeros, zeros)
        return np.vstack([np.array(linear)[:, :ARM_JOINTS], np.array(angular)[:, :ARM_JOINTS]])

    @staticmethod
    def _yoshikawa(j: np.ndarray) -> float:
        return float(np.sqrt(max(np.linalg.det(j @ j.T), 0.0)))

    def manipulability(self, joints: np.ndarray) -> float:
        """Yoshikawa's manipulability at `joints` over its value at the home joints."""
        return self._yoshikawa(self.jacobian(joints)) / self.home_manipulability

    def solve(self, target: Pose, joints: np.ndarray) -> np.ndarray:
        """Joints that put the camera at `target`, by damped least squares from `joints`, each
        step clipped to the joint limits (deterministic: the same start, the same solution). The
        arm's seventh degree of freedom is spent in the Jacobian's null space pulling the joints
        toward home, so that over an episode the posture does not drift into a limit."""
        q = np.array(joints, dtype=float)
        for _ in range(self.iterations):
            reached = self.camera_pose(q)
            error = np.concatenate([target.position - reached.position,
                                    rotation_vector(target.rotation @ reached.rotation.T)])
            if np.linalg.norm(error[:3]) < CONVERGED_M and np.linalg.norm(error[3:]) < CONVERGED_RAD:
                break
            j = self._jacobian_at(q)  # camera_pose just set the arm to q
            inverse = j.T @ np.linalg.inv(j @ j.T + self.damping ** 2 * np.eye(6))
            toward_home = self.home_gain * (self.home[:ARM_JOINTS] - q[:ARM_JOINTS])
            null_space = np.eye(ARM_JOINTS) - np.linalg.pinv(j) @ j  # exact: the pull moves no camera pose
            step = inverse @ error + null_space @ toward_home
            q[:ARM_JOINTS] = np.clip(q[:ARM_JOINTS] + step, self.lower, self.upper)
        return q

    def at_limit(self, joints: np.ndarray) -> bool:
        arm = joints[:ARM_JOINTS]
        return bool(np.any(arm <= self.lower + LIMIT_MARGIN) or np.any(arm >= self.upper - LIMIT_MARGIN))

