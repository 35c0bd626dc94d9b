"""Poses, rotations and the nine-camera array layout (numpy only).

Camera frames follow the OpenCV convention: x right, y down, z forward along the optical axis.
A pose is (R, t): R maps camera-frame vectors to world vectors, t is the camera centre in world.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

REFERENCE_INDEX = 4  # the centre camera of the 3x3 grid


@dataclass(frozen=True)
class Pose:
    rotation: np.ndarray  # 3x3, world_from_camera
    position: np.ndarray  # (3,), world

    def moved(self, delta_cam: np.ndarray, rotvec_cam: np.ndarray) -> "Pose":
        """Apply a translation and a small rotation both expressed in this camera's frame."""
        position = self.position + self.rotation @ delta_cam
        rotation = self.rotation @ rotvec_to_matrix(rotvec_cam)
        return Pose(rotation=orthonormalise(rotation), position=position)

    def quaternion_xyzw(self) -> np.ndarray:
        return matrix_to_quaternion_xyzw(self.rotation)


def rotvec_to_matrix(rotvec: np.ndarray) -> np.ndarray:
    """Rodrigues' formula for a rotation vector (axis times angle, radians)."""
    rotvec = np.asarray(rotvec, dtype=float)
    angle = float(np.linalg.norm(rotvec))
    if angle < 1e-15:
        return np.eye(3)
    k = rotvec / angle
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * kx + (1.0 - np.cos(angle)) * (kx @ kx)


def orthonormalise(rotation: np.ndarray) -> np.ndarray:
    """Project onto SO(3) so that many small updates do not accumulate drift."""
    u, _, vt = np.linalg.svd(rotation)
    r = u @ vt
    if np.linalg.det(r) < 0:
        u[:, -1] *= -1
        r = u @ vt
    return r


def look_along(forward_world: np.ndarray, up_world: np.ndarray = np.array([0.0, 0.0, 1.0])) -> np.ndarray:
    """Rotation of a camera whose optical axis is `forward_world` and whose image 'up' is `up_world`."""
    z = np.asarray(forward_world, dtype=float)
    z = z / np.linalg.norm(z)
    y = -(np.asarray(up_world, dtype=float) - np.dot(up_world, z) * z)  # image y points down
    y = y / np.linalg.norm(y)
    x = np.cross(y, z)
    return np.column_stack([x, y, z])


def matrix_to_quaternion_xyzw(rotation: np.ndarray) -> np.ndarray:
    m = rotation
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * np.sqrt(trace + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    q = np.asarray(q)
    return q if q[3] >= 0 else -q


GRID9 = tuple(range(9))  # the paper's 3x3 array: every camera


def reference_index(cameras: tuple[int, ...] | list[int]) -> int:
    """Where the reference camera sits among a layout's cameras (indices into the 3x3 grid)."""
    return list(cameras).index(REFERENCE_INDEX)


def camera_array_offsets(radius: float, angle_step_deg: float,
                         cameras: tuple[int, ...] | list[int] = GRID9) -> np.ndarray:
    """Centres of a layout's cameras (indices into the 3x3 grid) in the reference camera's frame,
    in grid order; the grid is row-major (a, b) in {-1,0,1}^2.

    The cameras lie on a sphere of `radius` centred `radius` in front of the reference camera:
    c(a, b) = r [sin(a θ) cos(b θ), sin(b θ), 1 - cos(a θ) cos(b θ)]. In the full grid, index 4
    is the reference.
    """
    theta = np.deg2rad(angle_step_deg)
    offsets = []
    for b in (-1, 0, 1):
        for a in (-1, 0, 1):
            offsets.append(
                radius
                * np.array(
                    [
                        np.sin(a * theta) * np.cos(b * theta),
                        np.sin(b * theta),
                        1.0 - np.cos(a * theta) * np.cos(b * theta),
                    ]
                )
            )
    return np.asarray(offsets)[list(cameras)]


def array_poses(reference: Pose, offsets: np.ndarray) -> list[Pose]:
    """World poses of the array cameras; all of them are parallel to the reference camera."""
    return [Pose(rotation=reference.rotation, position=reference.position + reference.rotation @ c) for c in offsets]


def quaternion_xyzw_to_matrix(q: np.ndarray) -> np.ndarray:
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
