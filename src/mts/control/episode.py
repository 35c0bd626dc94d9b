"""One servoing episode: render, observe, stop or move, and record every step.

The episode sees the simulator only through `render`, a function from a camera pose to an RGB
image, and through its body (mts.embodiment), which takes the camera to each commanded
pose and says where it got; so the servo logic never touches pybullet. Every step renders the
method's cameras at the pose the body reached; the method may look through more of them at the
same pose, and the renders are counted per step.

With w2 > 0, paper eq. 1's mobility term enters every method's gradient: the array's fit takes
each camera's m(x) beside its fruit size (mts.control.gradient); a gradient the method measured
without it (the CNN's, of the fruit size alone) gets w2 times the mobility gradient added, fitted
from the body's m(x) at the array's camera poses (kinematics only, nothing rendered), and its
own part weighted by w1.
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from mts.embodiment import Embodiment, FloatingCamera
from mts.control.gradient import ArrayGradient, array_geometry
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
    # What the method itself took the fruit size to be, where that was a prediction and
    # fruit_size was segmented after the episode for the metrics (Method.segments False).
    predicted_size: float | None = None
    extras: dict[str, float] = field(default_factory=dict)  # what the method reported (Observation.extras)
    body: dict[str, float] = field(default_factory=dict)  # the body's state at this pose (Reach.state)

    @property
    def grad_norm(self) -> float | None:
        return None if self.grad is None else float(np.linalg.norm(self.grad))


@dataclass
class EpisodeResult:
    method: str
    records: list[StepRecord]
    stop_reason: str
    stage_seconds: list[dict[str, float]] = field(default_factory=list)  # one dict per step
    renders: list[int] = field(default_factory=list)  # images rendered at each step

    @property
    def steps(self) -> int:
        """Guidance steps: the number of moves made (the last record is the final pose)."""
        return self.records[-1].step

    @property
    def final_pose(self) -> Pose:
        return self.records[-1].pose


class Views:
    """The renders of one step at one pose: the source's own cameras, then any it asks for; where
    the target's blob was at the previous step (the sources' `look.target`); and the body's m(x)
    at cameras of the array (`look.mobility`: None for a body without one)."""

    def __init__(self, render: Render, pose: Pose, target: tuple[float, float] | None = None,
                 body: Embodiment | None = None) -> None:
        self.render, self.pose, self.target = render, pose, target
        self.body = body if body is not None else FloatingCamera("floating")
        self.count, self.seconds = 0, 0.0

    def mobility(self, offsets: np.ndarray) -> np.ndarray | None:
        return self.body.mobility(array_poses(self.pose, offsets))

    def __call__(self, offsets: np.ndarray) -> list[np.ndarray]:
        t0 = time.perf_counter()
        images = [self.render(p) for p in array_poses(self.pose, offsets)]
        self.count += len(images)
        self.seconds += time.perf_counter() - t0
        return images


@dataclass
class Observed:
    """One step's record, its stop decision if the method made one, and its cost."""

    record: StepRecord
    stop: str | None
    seconds: dict[str, float]
    renders: int


def with_mobility(grad: np.ndarray, views: Views, controller: ControllerConfig, camera: CameraConfig) -> np.ndarray:
    """w1 times a gradient of the fruit size alone, plus w2 times the mobility gradient: the array's
    least-squares fit of the body's relative m(x) at the array's camera poses."""
    offsets, reference = array_geometry(camera)
    fit = ArrayGradient(offsets, 0.0, 1.0, reference)
    return controller.w1 * grad + controller.w2 * fit(np.ones(len(offsets)), views.mobility(offsets))


def observe_at(render: Render, source: GradientSource, pose: Pose, step: int, controller: ControllerConfig,
               camera: CameraConfig, keep_image: bool = False, target: tuple[float, float] | None = None,
               body: Embodiment | None = None, state: dict[str, float] | None = None) -> Observed:
    """What the source measures at `pose`: the step's record (gradient, fruit blob, rotation: the
    method's own or the centring rule's), its own stop reason if any, the seconds spent
    rendering, observing and updating, and the number of renders. `target`: where the target's
    blob was at the step before (None at the first step); `body` and `state`: what carries the
    camera and its state at `pose` (None: the floating camera)."""
    views = Views(render, pose, target, body)
    images = views(source.offsets)
    obs = source.observe(images, views)
    t2 = time.perf_counter()
    grad = obs.grad
    if controller.w2 > 0 and grad is not None and not obs.fits_mobility:
        grad = with_mobility(grad, views, controller, camera)
    rotation = obs.rotation if obs.rotation is not None else centring_rotation(
        obs.reference.centroid, camera.image_size, np.deg2rad(camera.fov_deg), controller.orientation_gain,
        controller.min_rotation)
    record = StepRecord(step=step, pose=pose, fruit_size=obs.reference.size, centroid=obs.reference.centroid,
                        grad=grad, rotation=rotation,
                        image=images[source.reference_index] if keep_image else None, extras=dict(obs.extras),
                        body=dict(state or {}))
    seconds = {"render": views.seconds, **obs.stage_seconds, "update": time.perf_counter() - t2}
    return Observed(record, obs.stop, seconds, views.count)


@dataclass(frozen=True)
class Method:
    """A servo method: its name and label in the run's files, where its gradient comes from and
    the N of its stop rule's running mean. Built from a method file (mts.config.methods).
    `start_shift` [m] moves its start a seeded random direction away from the trial's (the
    baseline against itself: the noise floor); 0 for a servo method. `segments` False: its fruit
    sizes are its own estimates, and the metrics segment the recorded views after the episode."""

    name: str
    label: str
    source: GradientSource
    grad_window: int
    start_shift: float = 0.0
    segments: bool = True


def shifted_start(start: Pose, distance: float) -> Pose:
    """`start` moved `distance` along a direction drawn from the start's own position bytes, so
    the same trial always gets the same shift, whatever ran before it."""
    if distance == 0.0:
        return start
    seed = int.from_bytes(hashlib.sha256(np.asarray(start.position, float).tobytes()).digest()[:8], "little")
    direction = np.random.default_rng(seed).normal(size=3)
    return Pose(rotation=start.rotation, position=start.position + distance * direction / np.linalg.norm(direction))


def run_episode(render: Render, method: Method, start: Pose, controller: ControllerConfig,
                camera: CameraConfig, keep_images: bool = False, body: Embodiment | None = None) -> EpisodeResult:
    """Servo with `method` from `start` until a stop rule fires: the method's own, else the
    default rules (fruit lost, size reached, running mean of the gradient norm, step cap), or the
    body's (the next commanded pose unreachable, a joint at its limit: the camera stays where it
    was). `body`: what carries the camera (None: the floating camera)."""
    body = body if body is not None else FloatingCamera("floating")
    source = method.source
    stop = StopRule(controller.grad_stop, method.grad_window, controller.size_stop, controller.max_steps)
    records: list[StepRecord] = []
    timings: list[dict[str, float]] = []
    renders: list[int] = []
    reached = body.start(shifted_start(start, method.start_shift))
    pose, step = reached.pose, 0
    while True:
        t0 = time.perf_counter()
        target = records[-1].centroid if records else None
        observed = observe_at(render, source, pose, step, controller, camera, keep_images, target, body,
                              reached.state)
        record = observed.record
        t2 = time.perf_counter()
        default = stop.update(step, record.fruit_size, record.grad_norm)
        reason = observed.stop if observed.stop is not None else default
        if step == 0 and reached.stop is not None:  # the start itself is beyond the body's reach
            reason = reached.stop
        if reason is None:
            reached = body.reach(pose.moved(controller.step_gain * record.grad, record.rotation))
            reason = reached.stop
        t3 = time.perf_counter()
        records.append(record)
        timings.append({**observed.seconds, "update": observed.seconds["update"] + t3 - t2, "total": t3 - t0})
        renders.append(observed.renders)
        if reason is not None:
            return EpisodeResult(method.name, records, reason, timings, renders)
        pose = reached.pose
        step += 1


def run_methods(render: Render, methods: list[Method], start: Pose, controller: ControllerConfig,
                camera: CameraConfig, body: Embodiment | None = None) -> list[EpisodeResult]:
    """Each method's episode from the same start in the same world, each on a body started afresh."""
    return [run_episode(render, m, start, controller, camera, body=body) for m in methods]
