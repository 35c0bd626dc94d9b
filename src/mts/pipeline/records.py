"""The rows a trial writes to trials.csv, trajectories.csv, timings.csv and trial_measures.csv."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from mts.config.schema import RootConfig
from mts.config.setting import Setting
from mts.control.episode import EpisodeResult, Method, run_methods
from mts.control.stopping import WRONG_FRUIT
from mts.paper_numbers import CLEAR_OCCLUSION
from mts.sim.scenarios import Trial
from mts.vision.segmentation import FruitSegmenter


@dataclass
class TrialRecord:
    trials: list[dict] = field(default_factory=list)
    trajectories: list[dict] = field(default_factory=list)
    timings: list[dict] = field(default_factory=list)
    measures: list[dict] = field(default_factory=list)

    def extend(self, other: "TrialRecord") -> None:
        self.trials += other.trials
        self.trajectories += other.trajectories
        self.timings += other.timings
        self.measures += other.measures


def run_trial(cfg: RootConfig, setting: Setting, trial: Trial, methods: list[Method]) -> TrialRecord:
    """Every method from the trial's start in its scene (of `setting`), and the rows they make."""
    scene = trial.scene
    record = TrialRecord()
    segmenter = FruitSegmenter(setting.segmentation)
    results = run_methods(scene.render, methods, scene.layout.start, cfg.controller, cfg.camera, cfg.robot)
    for method, result in zip(methods, results):
        if not method.segments:
            result = segmented_after(result, scene.render, segmenter)
        if ended_on_another_fruit(scene, result, segmenter):
            result = replace(result, stop_reason=WRONG_FRUIT)
        record.trials.append(trial_row(trial, result, scene.occlusion(result.final_pose)))
        record.trajectories += trajectory_rows(trial.index, result)
        record.timings += timing_rows(trial.index, result)
        record.measures.append(measure_row(trial.index, result, scene.occlusion))
    return record


def segmented_after(result: EpisodeResult, render, segmenter: FruitSegmenter) -> EpisodeResult:
    """The episode with every recorded view rendered again and segmented for the metrics (renders
    are a function of the pose alone); the method's own size estimates kept as predicted_size."""
    records, near = [], None
    for rec in result.records:
        blob = segmenter(render(rec.pose), near)
        near = blob.centroid
        records.append(replace(rec, fruit_size=blob.size, centroid=blob.centroid, predicted_size=rec.fruit_size))
    return replace(result, records=records)


def ended_on_another_fruit(scene, result: EpisodeResult, segmenter: FruitSegmenter) -> bool:
    """Whether less than half of the region the servo took for the target at its final view is
    the target's (the simulator's mask): it ended on another fruit."""
    final = result.records[-1]
    if final.centroid is None:
        return False
    blob, _, region = segmenter.segment(scene.render(final.pose), final.centroid)
    if not blob.found:
        return False
    chosen = region > 0
    return bool((chosen & scene.render_with_mask(final.pose)[1]).sum() < 0.5 * chosen.sum())


def steps_to_clear(result: EpisodeResult, occlusion) -> int | None:
    """The first step whose view hides at most CLEAR_OCCLUSION of the fruit (ground truth from the
    simulator, measured after the episode), None if no view did."""
    for rec in result.records:
        if occlusion(rec.pose) <= CLEAR_OCCLUSION:
            return rec.step
    return None


def measure_row(trial_index: int, result: EpisodeResult, occlusion) -> dict:
    """One row of trial_measures.csv: what Table 3's methods table adds per trial and method."""
    cleared = steps_to_clear(result, occlusion)
    return {"trial": trial_index, "method": result.method,
            "steps_to_clear": float("nan") if cleared is None else cleared,
            "renders_per_step": sum(result.renders) / len(result.renders), "observed_steps": len(result.records),
            "fallback_steps": int(sum(rec.extras.get("fell_back", 0.0) for rec in result.records))}


def trial_row(trial: Trial, result: EpisodeResult, final_occlusion: float) -> dict:
    """One row of trials.csv (sizes as fractions of the image)."""
    scene = trial.scene
    first, last = result.records[0], result.records[-1]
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
        **scene.layout.columns,  # every leaf's and fruit's pose, as the scene names them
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
            "grad_norm": nan if rec.grad is None else rec.grad_norm,
            "drot_x": rec.rotation[0], "drot_y": rec.rotation[1],
            **({} if rec.predicted_size is None else {"fruit_size_predicted": rec.predicted_size}),
            **rec.extras,
            **rec.body,  # the body's state: an arm's joint angles, manipulability and IK residual
        })
    return rows


def timing_rows(trial_index: int, result: EpisodeResult) -> list[dict]:
    """Rows of timings.csv, long format: one per step and stage, in milliseconds, with the step's
    renders."""
    return [
        {"trial": trial_index, "method": result.method, "step": step, "stage": stage, "ms": seconds * 1e3,
         "renders": renders}
        for step, (stages, renders) in enumerate(zip(result.stage_seconds, result.renders))
        for stage, seconds in stages.items()
    ]
