"""Eligible random scenes: the first seeds, in order, whose start hides part of the fruit."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Iterator

from mts.config.schema import RootConfig
from mts.config.setting import Setting
from mts.core.errors import UserError
from mts.sim.scene import Scene, draw_layout
from mts.vision.segmentation import FruitSegmenter

NOT_OCCLUDED = "not_occluded"
FULLY_HIDDEN = "fully_hidden"


class SeedCollision(UserError):
    """An evaluation scene seed is one the training data was made from."""


class TooFewScenes(UserError):
    """trials.max_candidates seeds gave fewer eligible scenes than the trials asked for."""


@dataclass
class Trial:
    index: int
    scene: Scene
    start_occlusion: float


@dataclass(frozen=True)
class TrialSpec:
    """What rebuilds a trial in another process: its scene follows from its seed alone."""

    index: int
    seed: int
    start_occlusion: float

    def build(self, setting: Setting) -> Trial:
        return Trial(index=self.index, scene=scene_for_seed(setting, self.seed), start_occlusion=self.start_occlusion)


def scene_for_seed(setting: Setting, seed: int) -> Scene:
    return Scene(setting, draw_layout(setting, seed))


def eligibility(cfg: RootConfig, scene: Scene, segmenter: FruitSegmenter) -> tuple[str | None, float]:
    """(skip reason or None, start occlusion) of a scene's start pose, from the simulator masks."""
    start = scene.layout.start
    occlusion = scene.occlusion(start)
    if occlusion < cfg.trials.min_occlusion:
        return NOT_OCCLUDED, occlusion
    if occlusion > cfg.trials.max_occlusion or not segmenter(scene.render(start)).found:
        return FULLY_HIDDEN, occlusion
    return None, occlusion


def eligible_trials(cfg: RootConfig, setting: Setting, first_seed: int, skipped: Counter, count: int,
                    forbidden: frozenset[int] | set[int] = frozenset()) -> Iterator[Trial]:
    """The first `count` scenes of `setting` with seeds first_seed, first_seed + 1, ... whose start
    is partly occluded (the bounds: cfg.trials).

    Ineligible seeds are counted in `skipped` by reason. The caller closes each trial's scene.
    Raises SeedCollision on a seed in `forbidden` (the training data's), and TooFewScenes after
    trials.max_candidates seeds, so a bad calibration cannot spin forever.
    """
    segmenter = FruitSegmenter(setting.segmentation)
    index = 0
    for seed in range(first_seed, first_seed + cfg.trials.max_candidates):
        if index == count:  # before the next seed, so the last candidate may give the last trial
            return
        if seed in forbidden:
            raise SeedCollision(f"evaluation scene seed {seed} was used to make the training data; "
                                "choose trials.seed outside the dataset's seeds")
        scene = scene_for_seed(setting, seed)
        reason, occlusion = eligibility(cfg, scene, segmenter)
        if reason is None:
            yield Trial(index=index, scene=scene, start_occlusion=occlusion)
            index += 1
        else:
            skipped[reason] += 1
            scene.close()
    if index == count:
        return
    raise TooFewScenes(
        f"only {index} of {count} eligible scenes among trials.max_candidates={cfg.trials.max_candidates} "
        f"seeds from {first_seed} (skipped: {dict(skipped)}); raise trials.max_candidates or check the scene sizes")


def eligible_specs(cfg: RootConfig, setting: Setting, first_seed: int, skipped: Counter, count: int,
                   forbidden: set[int]) -> list[TrialSpec]:
    """`eligible_trials` as specs for other processes, their scenes closed."""
    specs = []
    for trial in eligible_trials(cfg, setting, first_seed, skipped, count, forbidden):
        specs.append(TrialSpec(trial.index, trial.scene.layout.seed, trial.start_occlusion))
        trial.scene.close()
    return specs
