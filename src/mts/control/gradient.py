"""The 3DMTS direction gradient from the nine views (reference doc, "Direction gradient").

For each outer camera i at offset c_i (reference-camera frame) the relative change of the
objective, delta_i = w1 (p_i - p0)/p0 + w2 (m_i - m0)/m0, divided by |c_i| is a directional
derivative along u_i = c_i/|c_i|. The gradient is the least-squares linear field through those
eight derivatives: grad f = pinv(U) D. A linear field is therefore recovered exactly.
"""

from __future__ import annotations

import numpy as np

from mts.config.world import CameraConfig
from mts.geometry import REFERENCE_INDEX, camera_array_offsets, reference_index


def array_geometry(camera: CameraConfig) -> tuple[np.ndarray, int]:
    """The centres of the cameras of `camera.layout` (reference-camera frame) and which is the reference."""
    cameras = camera.layouts[camera.layout]
    return camera_array_offsets(camera.radius, camera.angle_step_deg, cameras), reference_index(cameras)


def relative_differences(values: np.ndarray, reference_index: int = REFERENCE_INDEX) -> np.ndarray:
    """(v_i - v0) / v0 for the outer cameras; 0 where v_i = 0 or v0 = 0 (nothing to compare)."""
    values = np.asarray(values, dtype=float)
    v0 = values[reference_index]
    outer = np.delete(values, reference_index)
    if v0 == 0:
        return np.zeros_like(outer)
    return np.where(outer == 0, 0.0, (outer - v0) / v0)


class ArrayGradient:
    """Least-squares gradient estimator for a fixed camera-array geometry."""

    def __init__(self, offsets: np.ndarray, w1: float, w2: float,
                 reference_index: int = REFERENCE_INDEX) -> None:
        outer = np.delete(np.asarray(offsets, dtype=float), reference_index, axis=0)
        self.reference_index = reference_index
        self.distances = np.linalg.norm(outer, axis=1)
        self.directions = outer / self.distances[:, None]
        self._solve = np.linalg.pinv(self.directions)  # 3 x 8, computed once per geometry
        self.w1, self.w2 = w1, w2

    def from_directional(self, derivatives: np.ndarray) -> np.ndarray:
        """Least-squares gradient from directional derivatives along the outer directions."""
        return self._solve @ np.asarray(derivatives, dtype=float)

    def __call__(self, sizes: np.ndarray, mobility: np.ndarray) -> np.ndarray:
        """Gradient of f = w1 p + w2 m (1/m, reference-camera frame) from per-camera values. As in
        the authors' code, a camera's whole difference, mobility part included, is 0 where it or
        the reference sees no fruit; without an arm m is constant and its part vanishes."""
        sizes = np.asarray(sizes, dtype=float)
        seen = (np.delete(sizes, self.reference_index) != 0) & (sizes[self.reference_index] != 0)
        delta = self.w1 * relative_differences(sizes, self.reference_index)
        delta = delta + self.w2 * np.where(seen, relative_differences(mobility, self.reference_index), 0.0)
        return self.from_directional(delta / self.distances)
