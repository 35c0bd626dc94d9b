"""Where the direction gradient comes from: the nine-camera array (3DMTS) or a CNN (Deep-3DMTS).

A gradient source names the camera offsets it needs rendered at every step and turns those
images into an observation: the gradient (None when the fruit is lost), the reference view's
fruit blob (for the orientation step, the stop rules and the metrics) and the time per stage.
A source may ask for more views at the same pose through `look` (counted as renders), finds
where the target was at the step before in `look.target` (the segmenter's hint among other
fruit), and may return its own orientation correction and stop decision; otherwise the episode's defaults (the
centring rule, the running-mean stop rules) decide. Sources see images only, never the simulator.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Protocol

import numpy as np

from mts.control.gradient import ArrayGradient
from mts.geometry import REFERENCE_INDEX
from mts.vision.segmentation import FruitBlob, FruitSegmenter


class Look(Protocol):
    """More views at the step's pose, and what the episode knows of the target so far."""

    target: tuple[float, float] | None  # the target's centroid at the previous step (px); None at the first

    def __call__(self, offsets: np.ndarray) -> list[np.ndarray]: ...  # camera offsets (K x 3) -> their images

    def mobility(self, offsets: np.ndarray) -> np.ndarray | None: ...  # the body's m(x) there (None: it has none)


def target_hint(look: Look | None) -> tuple[float, float] | None:
    return None if look is None else look.target


@dataclass
class Observation:
    grad: np.ndarray | None
    reference: FruitBlob
    stage_seconds: dict[str, float] = field(default_factory=dict)
    rotation: np.ndarray | None = None  # the method's own orientation correction; None = the centring rule
    stop: str | None = None  # the method's own stop reason; None = the default stop rules decide
    # Per-step values the method reports (written to trajectories.csv as columns of their own):
    # `fell_back` (1 where the step was the array's) is counted into the fallback share.
    extras: dict[str, float] = field(default_factory=dict)
    fits_mobility: bool = False  # the gradient has eq. 1's mobility term in it (the array's fit)


class GradientSource(Protocol):
    offsets: np.ndarray  # camera centres rendered at every step, reference-camera frame (K x 3)
    reference_index: int  # which of those is the reference camera

    def observe(self, images: list[np.ndarray], look: Look) -> Observation: ...


class ArraySource:
    """Standard 3DMTS: segment every view of the array (nine in the paper) and fit the
    gradient by least squares."""

    def __init__(self, offsets: np.ndarray, segmenter: FruitSegmenter, w1: float, w2: float,
                 reference: int = REFERENCE_INDEX) -> None:
        self.offsets = np.asarray(offsets, dtype=float)
        self.reference_index = reference
        self.segmenter = segmenter
        self.estimator = ArrayGradient(self.offsets, w1, w2, self.reference_index)

    def observe(self, images: list[np.ndarray], look: Look | None = None) -> Observation:
        t0 = time.perf_counter()
        k = self.reference_index
        reference = self.segmenter(images[k], target_hint(look))
        # The other cameras look for the target where the reference view found it (they are
        # parallel to it, a few centimetres aside).
        near = reference.centroid if reference.found else target_hint(look)
        blobs = [reference if i == k else self.segmenter(image, near) for i, image in enumerate(images)]
        t1 = time.perf_counter()
        grad = None
        if reference.found:
            sizes = np.array([b.size for b in blobs])
            # m(x) is asked for only where it weighs: on an arm it costs an IK solve per camera.
            mobility = look.mobility(self.offsets) if self.estimator.w2 > 0 and look is not None else None
            grad = self.estimator(sizes, np.ones(len(blobs)) if mobility is None else mobility)
        t2 = time.perf_counter()
        return Observation(grad=grad, reference=reference, stage_seconds={"segment": t1 - t0, "gradient": t2 - t1},
                           fits_mobility=True)


class CnnSource:
    """Deep-3DMTS: one reference image, the CNN's gradient; segmentation only for the
    orientation step, the stop rules and the metrics."""

    def __init__(self, predict: Callable[[np.ndarray], tuple[np.ndarray, dict[str, float]]],
                 segmenter: FruitSegmenter) -> None:
        self.offsets = np.zeros((1, 3))
        self.reference_index = 0
        self.predict = predict  # rgb -> (gradient, seconds per stage); torch lives behind it
        self.segmenter = segmenter

    def observe(self, images: list[np.ndarray], look: Look | None = None) -> Observation:
        grad, stages = self.predict(images[0])
        t0 = time.perf_counter()
        reference = self.segmenter(images[0], target_hint(look))
        stages = {**stages, "segment": time.perf_counter() - t0}
        return Observation(grad=grad if reference.found else None, reference=reference, stage_seconds=stages)


class CnnFullSource:
    """deep_3dmts_full: the gradient, the orientation correction and the fruit size all from the
    network's one look at the reference image; nothing is segmented in the loop (the stop rules
    read the predicted size, the fruit is never reported lost)."""

    def __init__(self, predict: Callable[[np.ndarray], tuple[np.ndarray, dict[str, float]]]) -> None:
        self.offsets = np.zeros((1, 3))
        self.reference_index = 0
        self.predict = predict  # rgb -> (grad_x, grad_y, grad_z, drot_x, drot_y, fruit_size), seconds

    def observe(self, images: list[np.ndarray], look: Look | None = None) -> Observation:
        out, stages = self.predict(images[0])
        size = float(min(max(out[5], 0.0), 1.0))
        return Observation(grad=out[:3], reference=FruitBlob(size=size, centroid=None), stage_seconds=stages,
                           rotation=np.array([out[3], out[4], 0.0]))


class HybridSource:
    """The CNN's gradient from the reference image, unless its uncertainty passes `threshold`:
    then the array's, from the other cameras rendered on that step only. The reference image is
    segmented for the orientation step and the stop rules, as in Deep-3DMTS."""

    def __init__(self, predict: Callable[[np.ndarray], tuple[np.ndarray, float, dict[str, float]]],
                 threshold: float, array: ArraySource, segmenter: FruitSegmenter) -> None:
        self.offsets = np.zeros((1, 3))
        self.reference_index = 0
        self.predict = predict  # rgb -> (outputs, uncertainty, seconds per stage)
        self.threshold = threshold
        self.array = array
        self.outer = np.delete(array.offsets, array.reference_index, axis=0)
        self.segmenter = segmenter

    def observe(self, images: list[np.ndarray], look: Look) -> Observation:
        out, uncertainty, stages = self.predict(images[0])
        if uncertainty > self.threshold:
            others = look(self.outer)
            k = self.array.reference_index
            obs = self.array.observe([*others[:k], images[0], *others[k:]], look)
            return Observation(grad=obs.grad, reference=obs.reference, stage_seconds={**stages, **obs.stage_seconds},
                               extras={"uncertainty": uncertainty, "fell_back": 1.0})
        t0 = time.perf_counter()
        reference = self.segmenter(images[0], target_hint(look))
        return Observation(grad=out[:3] if reference.found else None, reference=reference,
                           stage_seconds={**stages, "segment": time.perf_counter() - t0},
                           extras={"uncertainty": uncertainty, "fell_back": 0.0})
