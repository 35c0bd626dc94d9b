"""Which red region is the target: the rule `segmentation.target._target_` names.

A rule gets the external contours of the red mask, the image shape, and `near`: where the
target's blob was at the previous step (pixels), None at the first step of an episode, or where
the reference view found it, for the array's other cameras. It returns the index of the chosen
contour, or None when it has lost the target. Rules hold no state: what the episode knows of the
target travels in `near`, so an image's blob depends on the image and that point alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, ClassVar

import cv2
import numpy as np

from mts.core.checks import Within


@dataclass
class TargetRule:
    """Which red region is the target: `segmentation.target._target_` names the rule's class, a
    dataclass of this and its own keys (their ranges marks on the fields) with `choose(contours,
    shape, near, min_area)`, built by mts.pipeline.components."""

    _target_: str
    follows_target: ClassVar[bool] = False  # keeps to the target among other red fruit (TrackedBlob)


@dataclass
class LargestBlob(TargetRule):
    """The paper's rule: the largest red region, wherever it is (one fruit in view)."""

    def choose(self, contours: list[np.ndarray], shape: tuple[int, int], near: tuple[float, float] | None,
               min_area: float) -> int | None:
        return max(range(len(contours)), key=lambda i: cv2.contourArea(contours[i]))


def _distance(contour: np.ndarray, point: tuple[float, float]) -> float:
    """Pixels from the point to the region (0 inside it)."""
    return max(0.0, -cv2.pointPolygonTest(contour, (float(point[0]), float(point[1])), True))


@dataclass
class TrackedBlob(TargetRule):
    """The target among other fruit: at the start, the region nearest the image centre; then the
    region nearest where the target was. Regions smaller than the segmenter's minimum area are
    passed over; a target farther than `max_jump_px` from where it was is lost."""

    max_jump_px: Annotated[float, Within(0, open_low=True)]
    follows_target = True

    def choose(self, contours: list[np.ndarray], shape: tuple[int, int], near: tuple[float, float] | None,
               min_area: float) -> int | None:
        candidates = [i for i, c in enumerate(contours) if cv2.contourArea(c) >= min_area]
        if not candidates:
            return None
        point = near if near is not None else (0.5 * (shape[1] - 1), 0.5 * (shape[0] - 1))
        gaps = {i: _distance(contours[i], point) for i in candidates}
        best = min(candidates, key=lambda i: (gaps[i], -cv2.contourArea(contours[i])))
        return best if near is None or gaps[best] <= self.max_jump_px else None
