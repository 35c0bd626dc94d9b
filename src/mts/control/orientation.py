"""Keeping the fruit centred: the half-angle orientation correction (reference doc, "Update step")."""

from __future__ import annotations

import numpy as np


def centring_rotation(centroid: tuple[float, float] | None, image_size: int, fov_rad: float,
                      gain: float, min_rotation: float) -> np.ndarray:
    """Rotation vector (camera frame) that turns the optical axis part-way towards the centroid.

    The pixel offset from the image centre maps to angles by the small-angle rule
    theta = FOV * offset / size; `gain` of each is applied (0.5 in 3DMTS); angles below
    `min_rotation` are ignored, and there is never roll about the optical axis.
    """
    if centroid is None:
        return np.zeros(3)
    u, v = centroid
    theta_u = fov_rad * (u - image_size / 2) / image_size
    theta_v = fov_rad * (v - image_size / 2) / image_size
    rot_x = -gain * theta_v if abs(theta_v) >= min_rotation else 0.0
    rot_y = gain * theta_u if abs(theta_u) >= min_rotation else 0.0
    return np.array([rot_x, rot_y, 0.0])
