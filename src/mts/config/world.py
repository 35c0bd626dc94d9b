"""Schemas of the simulated world and the servo: camera, renderer, segmentation, controller and
the eligible trials (paper Table 1 and the 3DMTS reference). A scene's keys are its class's
(mts.sim.scene_keys), checked where it is built."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any


from mts.core.checks import Dotted, Length, NamesClass, Odd, Span, Within, require


FOV_DEG_RANGE = (1, 170)  # camera.fov_deg, degrees: a run's and a dataset's (mts.pipeline.dataset_meta)


@dataclass
class CameraConfig:
    layout: str  # which of `layouts` 3DMTS uses
    layouts: dict[str, list[int]]  # name -> the cameras it uses, indices into the 3x3 grid (row-major, 4 = reference)
    radius: Annotated[float, Within(0, open_low=True)]  # paper Table 1
    angle_step_deg: Annotated[float, Within(0, 90, open_low=True, open_high=True)]
    image_size: Annotated[int, Within(32, 2048, integer=True)]
    fov_deg: Annotated[float, Within(*FOV_DEG_RANGE)]
    near: Annotated[float, Within(0, open_low=True)]
    far: float

    def check(self, key: str) -> None:
        require(self.layout in self.layouts, f"{key}.layout", self.layout, f"must be one of {', '.join(self.layouts)}")
        for name, cameras in self.layouts.items():
            require(len(set(cameras)) == len(cameras) and set(cameras) <= set(range(9)) and 4 in cameras,
                    f"{key}.layouts.{name}", cameras,
                    "must list distinct cameras of the 3x3 grid (0-8), the reference (4) among them")
        require(self.far > self.near, f"{key}.far", self.far, f"must exceed {key}.near")


UNIT = Within(0, 1)


@dataclass
class RendererConfig:
    # The backend class's dotted path (mts.sim.renderers: TinyRenderer, EglRenderer, or a user's),
    # built and checked where worlds are built (mts.pipeline.components).
    backend: Annotated[str, Dotted()]
    light_direction: Annotated[list[float], Length(3)]
    ambient: Annotated[float, UNIT]
    diffuse: Annotated[float, UNIT]
    specular: Annotated[float, UNIT]


@dataclass
class SegmentationConfig:
    low_hue: Annotated[list[int], Span(0, 180)]  # OpenCV hue, 0-180
    high_hue: Annotated[list[int], Span(0, 180)]  # wrap-around red band
    min_saturation: Annotated[int, Within(0, 255, integer=True)]
    min_value: Annotated[int, Within(0, 255, integer=True)]
    kernel: Annotated[int, Within(1, integer=True), Odd()]  # erode-then-dilate kernel, px
    min_area_px: Annotated[int, Within(1, integer=True)]  # a chosen region smaller than this means "no fruit"
    # which red region is the target: a TargetRule node (built by mts.pipeline.components)
    target: Annotated[Any, NamesClass()]


@dataclass
class ControllerConfig:
    w1: Annotated[float, UNIT]  # weight of the fruit size p(x), paper eq. 1
    w2: Annotated[float, UNIT]  # weight of the arm mobility m(x)
    step_gain: Annotated[float, Within(0, open_low=True)]  # lambda: translation = lambda * grad f (grad in 1/m)
    grad_stop: Annotated[float, Within(0)]  # stop when the running mean of |grad f| falls below this
    # N of that running mean for 3DMTS (the data servo; conf/method/3dmts.yaml reads it)
    grad_window: Annotated[int, Within(1, integer=True)]
    size_stop: Annotated[float, Within(0, 1, open_low=True)]  # stop when the reference fruit size reaches this fraction
    max_steps: Annotated[int, Within(1, 10000, integer=True)]
    orientation_gain: Annotated[float, UNIT]  # fraction of the centroid angle corrected per step
    min_rotation: Annotated[float, Within(0)]  # rad; smaller corrections are ignored

    def check(self, key: str) -> None:
        require(abs(self.w1 + self.w2 - 1.0) < 1e-9, f"{key}.w2", self.w2, f"w1 + w2 must equal 1 (w1={self.w1})")


@dataclass
class TrialsConfig:
    n_trials: Annotated[int, Within(1, 100000, integer=True)]
    seed: Annotated[int, Within(0, integer=True)]  # first scene seed; candidates are seed, seed + 1, ...
    # A start is eligible when the fruit is partly, not fully, hidden by the leaf. "Not occluded"
    # means less than min_occlusion of the fruit hidden; "fully hidden" means more than
    # max_occlusion hidden or nothing segmentable left (simulator masks, reference camera).
    min_occlusion: Annotated[float, Within(0, 1, open_high=True)]
    max_occlusion: Annotated[float, Within(0, 1, open_low=True)]
    max_candidates: int  # give up when this many seeds produced too few eligible scenes

    def check(self, key: str) -> None:
        require(self.min_occlusion < self.max_occlusion, f"{key}.max_occlusion", self.max_occlusion,
                f"must exceed {key}.min_occlusion")
        require(self.max_candidates >= self.n_trials, f"{key}.max_candidates", self.max_candidates,
                f"must be >= {key}.n_trials={self.n_trials} (each trial is a candidate scene)")
