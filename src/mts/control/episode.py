"""One servoing episode: render, observe, stop or move, and record every step.

The episode sees the simulator only through `render`, a function from a camera pose to an RGB
image, so the servo logic never touches pybullet.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from mts.control.orientation import centring_rotation
from mts.control.sources import GradientSource
from mts.control.stopping import StopRule
from mts.geometry import Pose, array_poses
from mts.config.schema import CameraConfig, ControllerConfig

Render = Callable[[Pose], np.ndarray]


@dataclass
class StepRecord:
    step: int
    pose: Pose  # reference camera, where the image was taken
    fruit_size: float
    centroid: tuple[float, float] | None
    grad: np.ndarray | None  # measured at this same pose; None when the fruit was lost
    rotation: np.ndarray  # orientation delta applied after this step (camera frame rot. vector)
    image: np.ndarray | None = None  # the reference image, kept only on request

    @property
    def grad_norm(self) -> float | None:
        return None if self.grad is None else float(np.linalg.norm(self.grad))


@dataclass
class EpisodeResult:
    method: str
    records: list[StepRecord]
    stop_reason: str
    stage_seconds: list[dict[str, float]] = field(default_factory=list)  # one dict per step

    @property
    def steps(self) -> int:
        """Guidance steps: the number of moves made (the last record is the final pose)."""
        return self.records[-1].step

    @property
    def final_pose(self) -> Pose:
        return self.records[-1].pose


def observe_at(render: Render, source: GradientSource, pose: Pose, step: int, controller: ControllerConfig,
               camera: CameraConfig, keep_image: bool = False) -> tuple[StepRecord, dict[str, float]]:
    """What the source measures at `pose`: the step's record (gradient, fruit blob, centring
    rotation) and the seconds spent rendering, observing and updating."""
    t0 = time.perf_counter()
    images = [render(p) for p in array_poses(pose, source.offsets)]
    t1 = time.perf_counter()
    obs = source.observe(images)
    t2 = time.perf_counter()
    rotation = centring_rotation(obs.reference.centroid, camera.image_size, np.deg2rad(camera.fov_deg),
                                 controller.orientation_gain, controller.min_rotation)
    record = StepRecord(step=step, pose=pose, fruit_size=obs.reference.size, centroid=obs.reference.centroid,
                        grad=obs.grad, rotation=rotation,
                        image=images[source.reference_index] if keep_image else None)
    return record, {"render": t1 - t0, **obs.stage_seconds, "update": time.perf_counter() - t2}


@dataclass(frozen=True)
class Method:
    """A servo method: its name and label in the run's files, where its gradient comes from and
    the N of its stop rule's running mean. Built from a method file (mts.config.methods)."""

    name: str
    label: str
    source: GradientSource
    grad_window: int


def run_episode(render: Render, method: Method, start: Pose, controller: ControllerConfig,
                camera: CameraConfig, keep_images: bool = False) -> EpisodeResult:
    """Servo with `method` from `start` until a stop rule fires."""
    source = method.source
    stop = StopRule(controller.grad_stop, method.grad_window, controller.size_stop, controller.max_steps)
    records: list[StepRecord] = []
    timings: list[dict[str, float]] = []
    pose = start
    step = 0
    while True:
        t0 = time.perf_counter()
        record, seconds = observe_at(render, source, pose, step, controller, camera, keep_images)
        t2 = time.perf_counter()
        reason = stop.update(step, record.fruit_size, record.grad_norm)
        if reason is None:
            next_pose = pose.moved(controller.step_gain * record.grad, record.rotation)
        t3 = time.perf_counter()
        records.append(record)
        timings.append({**seconds, "update": seconds["update"] + t3 - t2, "total": t3 - t0})
        if reason is not None:
            return EpisodeResult(method.name, records, reason, timings)
        pose = next_pose
        step += 1


def run_methods(render: Render, methods: list[Method], start: Pose, controller: ControllerConfig,
                camera: CameraConfig) -> list[EpisodeResult]:
    """Each method's episode from the same start in the same world."""
    return [run_episode(render, m, start, controller, camera) for m in methods]
