"""Eligible random scenes and the trial rows drawn from their episodes."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Iterator

from mts.experiments.episode import EpisodeResult
from mts.geometry import camera_array_offsets
from mts.control.sources import ArraySource, CnnSource, GradientSource
from mts.schema import RootConfig
from mts.sim.scene import Scene, draw_layout
from mts.vision.segmentation import FruitSegmenter

NOT_OCCLUDED = "not_occluded"
FULLY_HIDDEN = "fully_hidden"


@dataclass
class Trial:
    index: int
    scene: Scene
    start_occlusion: float


def scene_for_seed(cfg: RootConfig, seed: int) -> Scene:
    return Scene(cfg.scene, cfg.camera, cfg.renderer, draw_layout(cfg.scene, seed))


def eligibility(cfg: RootConfig, scene: Scene, segmenter: FruitSegmenter) -> tuple[str | None, float]:
    """(skip reason or None, start occlusion) of a scene's start pose, from the simulator masks."""
    start = scene.layout.start
    occlusion = scene.occlusion(start)
    if occlusion < cfg.trials.min_occlusion:
        return NOT_OCCLUDED, occlusion
    if occlusion > cfg.trials.max_occlusion or not segmenter(scene.render(start)).found:
        return FULLY_HIDDEN, occlusion
    return None, occlusion


def eligible_trials(cfg: RootConfig, first_seed: int, skipped: Counter, count: int,
                    forbidden: frozenset[int] | set[int] = frozenset()) -> Iterator[Trial]:
    """The first `count` scenes with seeds first_seed, first_seed + 1, ... whose start is partly
    occluded.

    Ineligible seeds are counted in `skipped` by reason. The caller closes each trial's scene.
    Raises RuntimeError on a seed in `forbidden` (the training data's), and after
    trials.max_candidates seeds, so a bad calibration cannot spin forever.
    """
    segmenter = FruitSegmenter(cfg.segmentation)
    index = 0
    for seed in range(first_seed, first_seed + cfg.trials.max_candidates):
        if index == count:
            return
        if seed in forbidden:
            raise RuntimeError(f"evaluation scene seed {seed} was used to make the training "
                               "data; choose trials.seed outside the dataset's seeds")
        scene = scene_for_seed(cfg, seed)
        reason, occlusion = eligibility(cfg, scene, segmenter)
        if reason is None:
            yield Trial(index=index, scene=scene, start_occlusion=occlusion)
            index += 1
        else:
            skipped[reason] += 1
            scene.close()
    raise RuntimeError(
        f"only {index} eligible scenes among {cfg.trials.max_candidates} seeds from {first_seed} "
        f"(skipped: {dict(skipped)}); raise trials.max_candidates or check the scene sizes")


@dataclass(frozen=True)
class TrialSpec:
    """What rebuilds a trial in another process: the scene follows from its seed."""
    index: int
    seed: int
    start_occlusion: float

    def build(self, cfg: RootConfig) -> Trial:
        """The trial's scene in the state it was picked in.

        The eligibility check runs again because TinyRenderer's images depend, by a pixel now
        and then, on how many renders with a segmentation mask came before in the same pybullet
        world (their parity, as measured; `Scene.occlusion` makes two): with the same calls the
        rebuilt scene renders exactly what the original did.
        """
        scene = scene_for_seed(cfg, self.seed)
        eligibility(cfg, scene, FruitSegmenter(cfg.segmentation))
        return Trial(index=self.index, scene=scene, start_occlusion=self.start_occlusion)


def eligible_specs(cfg: RootConfig, first_seed: int, skipped: Counter, count: int,
                   forbidden: set[int]) -> list[TrialSpec]:
    """`eligible_trials` as specs for other processes, their scenes closed."""
    specs = []
    for trial in eligible_trials(cfg, first_seed, skipped, count, forbidden):
        specs.append(TrialSpec(trial.index, trial.scene.layout.seed, trial.start_occlusion))
        trial.scene.close()
    return specs


def array_source(cfg: RootConfig) -> ArraySource:
    offsets = camera_array_offsets(cfg.camera.radius, cfg.camera.angle_step_deg)
    return ArraySource(offsets, FruitSegmenter(cfg.segmentation), cfg.controller.w1, cfg.controller.w2)


def compared_methods(cfg: RootConfig, predict) -> list[tuple[GradientSource, int]]:
    """The baseline and Deep-3DMTS (around a CNN predictor), each with its stop-rule window N."""
    deep = CnnSource(predict, FruitSegmenter(cfg.segmentation))
    return [(array_source(cfg), cfg.controller.grad_window), (deep, cfg.evaluation.grad_window)]


def trial_row(trial: Trial, result: EpisodeResult, final_occlusion: float) -> dict:
    """One row of trials.csv (sizes as fractions of the image)."""
    scene = trial.scene
    first, last = result.records[0], result.records[-1]
    fruit = scene.cfg.fruit.position
    return {
        "trial": trial.index,
        "scene_seed": scene.layout.seed,
        "method": result.method,
        "steps": result.steps,
        "stop_reason": result.stop_reason,
        "start_size": first.fruit_size,
        "final_size": last.fruit_size,
        "start_occlusion": trial.start_occlusion,
        "final_occlusion": final_occlusion,
        "start_x": first.pose.position[0], "start_y": first.pose.position[1], "start_z": first.pose.position[2],
        "final_x": last.pose.position[0], "final_y": last.pose.position[1], "final_z": last.pose.position[2],
        "leaf_x": scene.layout.leaf_position[0], "leaf_y": scene.layout.leaf_position[1],
        "leaf_z": scene.layout.leaf_position[2], "leaf_angle": scene.layout.leaf_angle,
        "fruit_x": fruit[0], "fruit_y": fruit[1], "fruit_z": fruit[2],
    }


def trajectory_rows(trial_index: int, result: EpisodeResult) -> list[dict]:
    """Rows of trajectories.csv: one per recorded step (grad NaN where the fruit was lost)."""
    nan = float("nan")
    rows = []
    for rec in result.records:
        grad = rec.grad if rec.grad is not None else [nan, nan, nan]
        q = rec.pose.quaternion_xyzw()
        rows.append({
            "trial": trial_index, "method": result.method, "step": rec.step,
            "x": rec.pose.position[0], "y": rec.pose.position[1], "z": rec.pose.position[2],
            "qx": q[0], "qy": q[1], "qz": q[2], "qw": q[3],
            "fruit_size": rec.fruit_size,
            "grad_x": grad[0], "grad_y": grad[1], "grad_z": grad[2],
            "grad_norm": nan if rec.grad is None else float((rec.grad ** 2).sum() ** 0.5),
            "drot_x": rec.rotation[0], "drot_y": rec.rotation[1],
        })
    return rows


def timing_rows(trial_index: int, result: EpisodeResult) -> list[dict]:
    """Rows of timings.csv, long format: one per step and stage, in milliseconds."""
    return [
        {"trial": trial_index, "method": result.method, "step": step, "stage": stage, "ms": seconds * 1e3}
        for step, stages in enumerate(result.stage_seconds) for stage, seconds in stages.items()
    ]
