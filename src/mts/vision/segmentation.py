"""Red-fruit segmentation by HSV colour thresholding (3DMTS reference doc, "Segmentation"); the
target's region among the red ones is the choice of the rule `segmentation.target` names
(mts.vision.targets: the paper's largest region, or the target tracked among other fruit).

Deviation from the reference: the fruit size p is the pixel count of the largest external
contour's region (its filled contour intersected with the colour mask), not `cv2.contourArea`.
contourArea runs through boundary pixel centres and so under-counts by about half the
perimeter, roughly 10 % for the small, partly hidden start blobs (~400 px); the pixel count
matches the simulator's mask.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from mts.config.schema import SegmentationConfig


@dataclass(frozen=True)
class FruitBlob:
    size: float  # fraction of the image area, in [0, 1]; 0 when no fruit was found
    centroid: tuple[float, float] | None  # (u, v) in pixels, None when no fruit was found
    pixels: int = 0

    @property
    def found(self) -> bool:
        return self.centroid is not None


NO_FRUIT = FruitBlob(size=0.0, centroid=None, pixels=0)
Point = tuple[float, float]  # (u, v) in pixels


class FruitSegmenter:
    def __init__(self, cfg: SegmentationConfig) -> None:
        self.cfg = cfg
        self._kernel = np.ones((cfg.kernel, cfg.kernel), np.uint8)
        s, v = cfg.min_saturation, cfg.min_value
        self._bands = [
            (np.array([cfg.low_hue[0], s, v], np.uint8), np.array([cfg.low_hue[1], 255, 255], np.uint8)),
            (np.array([cfg.high_hue[0], s, v], np.uint8), np.array([cfg.high_hue[1], 255, 255], np.uint8)),
        ]

    def mask(self, rgb: np.ndarray) -> np.ndarray:
        """Colour mask of red pixels after the erode-then-dilate clean-up (uint8, 0 or 255)."""
        hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
        (lo1, hi1), (lo2, hi2) = self._bands
        red = cv2.bitwise_or(cv2.inRange(hsv, lo1, hi1), cv2.inRange(hsv, lo2, hi2))
        return cv2.dilate(cv2.erode(red, self._kernel), self._kernel)

    def outline(self, rgb: np.ndarray, near: Point | None = None) -> np.ndarray | None:
        """The segmented fruit's outline (OpenCV contour), None when no fruit is found."""
        blob, contour, _ = self.segment(rgb, near)
        return contour if blob.found else None

    def __call__(self, rgb: np.ndarray, near: Point | None = None) -> FruitBlob:
        return self.segment(rgb, near)[0]

    def segment(self, rgb: np.ndarray, near: Point | None = None
                ) -> tuple[FruitBlob, np.ndarray | None, np.ndarray | None]:
        """The target's blob, the outline of the red region it was measured in, and that region
        (uint8 mask). Which region is the target is the rule's choice (`segmentation.target`);
        `near` is where the target was (None at an episode's first step)."""
        red = self.mask(rgb)
        contours, _ = cv2.findContours(red, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        if not contours:
            return NO_FRUIT, None, None
        chosen = self.cfg.target.choose(list(contours), red.shape, near, self.cfg.min_area_px)
        if chosen is None:  # the rule lost the target
            return NO_FRUIT, None, None
        outline = contours[chosen]
        region = np.zeros_like(red)
        cv2.drawContours(region, [outline], -1, 255, thickness=cv2.FILLED)
        region = cv2.bitwise_and(region, red)
        moments = cv2.moments(region, binaryImage=True)
        pixels = int(moments["m00"])
        if pixels < self.cfg.min_area_px:
            return NO_FRUIT, outline, region
        centroid = (moments["m10"] / pixels, moments["m01"] / pixels)
        return FruitBlob(size=pixels / red.size, centroid=centroid, pixels=pixels), outline, region
