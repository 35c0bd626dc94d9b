"""Schemas of the simulated world and the servo: camera, renderer, segmentation, controller and
the eligible trials (paper Table 1 and the 3DMTS reference). A scene's keys are its class's
(mts.sim.scene_keys), checked where it is built."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


from mts.config.checks import dotted, in_range, interval, names_class, positive, require, unit_interval, vector


FOV_DEG_RANGE = (1, 170)  # camera.fov_deg, degrees: a run's and a dataset's (mts.pipeline.dataset_meta)


@dataclass
class CameraConfig:
    layout: str  # which of `layouts` 3DMTS uses
    layouts: dict[str, list[int]]  # name -> the cameras it uses, indices into the 3x3 grid (row-major, 4 = reference)
    radius: float  # paper Table 1
    angle_step_deg: float
    image_size: int
    fov_deg: float
    near: float
    far: float

    def check(self, key: str) -> None:
        require(self.layout in self.layouts, f"{key}.layout", self.layout, f"must be one of {', '.join(self.layouts)}")
        for name, cameras in self.layouts.items():
            require(len(set(cameras)) == len(cameras) and set(cameras) <= set(range(9)) and 4 in cameras,
                    f"{key}.layouts.{name}", cameras,
                    "must list distinct cameras of the 3x3 grid (0-8), the reference (4) among them")
        positive(self.radius, f"{key}.radius")
        require(0 < self.angle_step_deg < 90, f"{key}.angle_step_deg", self.angle_step_deg, "must lie in (0, 90)")
        require(32 <= self.image_size <= 2048, f"{key}.image_size", self.image_size, "must lie in [32, 2048]")
        in_range(self.fov_deg, FOV_DEG_RANGE, f"{key}.fov_deg")
        positive(self.near, f"{key}.near")
        require(self.far > self.near, f"{key}.far", self.far, f"must exceed {key}.near")


@dataclass
class RendererConfig:
    backend: str  # the backend class's dotted path (mts.sim.renderers: TinyRenderer, EglRenderer, or a user's)
    light_direction: list[float]
    ambient: float
    diffuse: float
    specular: float

    def check(self, key: str) -> None:
        dotted(self.backend, f"{key}.backend")  # the class is checked where worlds are built (mts.pipeline.components)
        vector(self.light_direction, f"{key}.light_direction")
        for name in ("ambient", "diffuse", "specular"):
            unit_interval(getattr(self, name), f"{key}.{name}")


@dataclass
class SegmentationConfig:
    low_hue: list[int]  # OpenCV hue, 0-180
    high_hue: list[int]  # wrap-around red band
    min_saturation: int
    min_value: int
    kernel: int  # erode-then-dilate kernel, px
    min_area_px: int  # a chosen region smaller than this means "no fruit"
    target: Any  # which red region is the target: a TargetRule node (built by mts.pipeline.components)

    def check(self, key: str) -> None:
        names_class(self.target, f"{key}.target")
        interval(self.low_hue, f"{key}.low_hue", 0, 180)
        interval(self.high_hue, f"{key}.high_hue", 0, 180)
        require(0 <= self.min_saturation <= 255, f"{key}.min_saturation", self.min_saturation, "must lie in [0, 255]")
        require(0 <= self.min_value <= 255, f"{key}.min_value", self.min_value, "must lie in [0, 255]")
        require(self.kernel >= 1 and self.kernel % 2 == 1, f"{key}.kernel", self.kernel, "must be an odd number >= 1")
        require(self.min_area_px >= 1, f"{key}.min_area_px", self.min_area_px, "must be >= 1")


@dataclass
class ControllerConfig:
    w1: float  # weight of the fruit size p(x), paper eq. 1
    w2: float  # weight of the arm mobility m(x)
    step_gain: float  # lambda: translation = lambda * grad f (grad in 1/m)
    grad_stop: float  # stop when the running mean of |grad f| falls below this
    grad_window: int  # N of that running mean for 3DMTS (the data servo; conf/method/3dmts.yaml reads it)
    size_stop: float  # stop when the reference fruit size reaches this fraction
    max_steps: int
    orientation_gain: float  # fraction of the centroid angle corrected per step
    min_rotation: float  # rad; smaller corrections are ignored

    def check(self, key: str) -> None:
        unit_interval(self.w1, f"{key}.w1")
        unit_interval(self.w2, f"{key}.w2")
        require(abs(self.w1 + self.w2 - 1.0) < 1e-9, f"{key}.w2", self.w2, f"w1 + w2 must equal 1 (w1={self.w1})")
        positive(self.step_gain, f"{key}.step_gain")
        require(self.grad_stop >= 0, f"{key}.grad_stop", self.grad_stop, "must be >= 0")
        require(self.grad_window >= 1, f"{key}.grad_window", self.grad_window, "must be >= 1")
        unit_interval(self.size_stop, f"{key}.size_stop", open_low=True)
        require(1 <= self.max_steps <= 10000, f"{key}.max_steps", self.max_steps, "must lie in [1, 10000]")
        unit_interval(self.orientation_gain, f"{key}.orientation_gain")
        require(self.min_rotation >= 0, f"{key}.min_rotation", self.min_rotation, "must be >= 0")


@dataclass
class TrialsConfig:
    n_trials: int
    seed: int  # first scene seed; candidates are seed, seed + 1, ...
    # A start is eligible when the fruit is partly, not fully, hidden by the leaf. "Not occluded"
    # means less than min_occlusion of the fruit hidden; "fully hidden" means more than
    # max_occlusion hidden or nothing segmentable left (simulator masks, reference camera).
    min_occlusion: float
    max_occlusion: float
    max_candidates: int  # give up when this many seeds produced too few eligible scenes

    def check(self, key: str) -> None:
        require(1 <= self.n_trials <= 100000, f"{key}.n_trials", self.n_trials, "must lie in [1, 100000]")
        require(self.seed >= 0, f"{key}.seed", self.seed, "must be >= 0")
        unit_interval(self.min_occlusion, f"{key}.min_occlusion", open_high=True)
        unit_interval(self.max_occlusion, f"{key}.max_occlusion", open_low=True)
        require(
            self.min_occlusion < self.max_occlusion, f"{key}.max_occlusion", self.max_occlusion,
            f"must exceed {key}.min_occlusion",
        )
        require(self.max_candidates >= self.n_trials, f"{key}.max_candidates", self.max_candidates,
                 f"must be >= {key}.n_trials")
