"""A user's own servo method, defined outside `mts`: approach along the ray through the fruit's
centroid in the reference image, slowing down as the fruit nears a target size.

It shows the whole contract of a method component: a factory named by `_target_` in a method
file, called with an `mts.control.methods.MethodContext` and the file's keys, returning an
`mts.control.episode.Method` around a gradient source (`offsets`, `reference_index`, `observe`).
"""

from __future__ import annotations

import numpy as np

from mts.control.episode import Method
from mts.control.methods import MethodContext
from mts.control.sources import Observation
from mts.vision.segmentation import FruitSegmenter


class CentroidApproach:
    """One camera; the 'gradient' is `gain` times the unit ray through the fruit's centroid,
    scaled by how far the fruit is from `target_size`."""

    def __init__(self, segmenter: FruitSegmenter, image_size: int, fov_deg: float, gain: float,
                 target_size: float) -> None:
        self.offsets = np.zeros((1, 3))
        self.reference_index = 0
        self.segmenter = segmenter
        self.focal = image_size / 2 / np.tan(np.deg2rad(fov_deg) / 2)
        self.centre = image_size / 2
        self.gain, self.target_size = gain, target_size

    def observe(self, images: list[np.ndarray], look=None) -> Observation:
        blob = self.segmenter(images[0])
        if not blob.found:
            return Observation(grad=None, reference=blob)
        u, v = blob.centroid
        ray = np.array([u - self.centre, v - self.centre, self.focal])  # camera frame: x right, y down, z forward
        remaining = max(0.0, 1.0 - blob.size / self.target_size)
        return Observation(grad=self.gain * remaining * ray / np.linalg.norm(ray), reference=blob)


def centroid_approach(context: MethodContext, name: str, label: str, grad_window: int, gain: float,
                      target_size: float) -> Method:
    camera = context.cfg.camera
    source = CentroidApproach(FruitSegmenter(context.segmentation), camera.image_size, camera.fov_deg, gain,
                              target_size)
    return Method(name, label, source, grad_window)
