"""Where the direction gradient comes from: the nine-camera array (3DMTS) or, later, a CNN.

A gradient source names the camera offsets it needs rendered at each step and turns those
images into an observation: the gradient (None when the fruit is lost), the reference view's
fruit blob (for the orientation step, the stop rules and the metrics) and the time per stage.
Sources see images only, never the simulator.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Protocol

import numpy as np

from mts.control.gradient import ArrayGradient
from mts.geometry import REFERENCE_INDEX
from mts.vision.segmentation import FruitBlob, FruitSegmenter


@dataclass
class Observation:
    grad: np.ndarray | None
    reference: FruitBlob
    stage_seconds: dict[str, float] = field(default_factory=dict)


class GradientSource(Protocol):
    offsets: np.ndarray  # camera centres to render, reference-camera frame (K x 3)
    reference_index: int  # which of those is the reference camera

    def observe(self, images: list[np.ndarray]) -> Observation: ...


def no_arm_mobility(n_cameras: int) -> np.ndarray:
    """m(x) without an arm model: constant, so its relative differences vanish."""
    return np.ones(n_cameras)


class ArraySource:
    """Standard 3DMTS: segment every view of the array (nine in the paper) and fit the
    gradient by least squares."""

    def __init__(self, offsets: np.ndarray, segmenter: FruitSegmenter, w1: float, w2: float,
                 mobility: Callable[[int], np.ndarray] = no_arm_mobility, reference: int = REFERENCE_INDEX) -> None:
        self.offsets = np.asarray(offsets, dtype=float)
        self.reference_index = reference
        self.segmenter = segmenter
        self.estimator = ArrayGradient(self.offsets, w1, w2, self.reference_index)
        self.mobility = mobility

    def observe(self, images: list[np.ndarray]) -> Observation:
        t0 = time.perf_counter()
        blobs = [self.segmenter(image) for image in images]
        t1 = time.perf_counter()
        reference = blobs[self.reference_index]
        grad = None
        if reference.found:
            sizes = np.array([b.size for b in blobs])
            grad = self.estimator(sizes, self.mobility(len(blobs)))
        t2 = time.perf_counter()
        return Observation(grad=grad, reference=reference, stage_seconds={"segment": t1 - t0, "gradient": t2 - t1})


class CnnSource:
    """Deep-3DMTS: one reference image, the CNN's gradient; segmentation only for the
    orientation step, the stop rules and the metrics."""

    def __init__(self, predict: Callable[[np.ndarray], tuple[np.ndarray, dict[str, float]]],
                 segmenter: FruitSegmenter) -> None:
        self.offsets = np.zeros((1, 3))
        self.reference_index = 0
        self.predict = predict  # rgb -> (gradient, seconds per stage); torch lives behind it
        self.segmenter = segmenter

    def observe(self, images: list[np.ndarray]) -> Observation:
        grad, stages = self.predict(images[0])
        t0 = time.perf_counter()
        reference = self.segmenter(images[0])
        stages = {**stages, "segment": time.perf_counter() - t0}
        return Observation(grad=grad if reference.found else None, reference=reference, stage_seconds=stages)
