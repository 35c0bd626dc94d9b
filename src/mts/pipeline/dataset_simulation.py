"""Simulating candidate seeds for the training data (paper section 3.1).

Candidate scene seeds dataset.seed, dataset.seed + 1, ... are simulated (in worker processes or
Ray tasks if asked: the `executor` group) and each finished seed is stored at once in the entry's
work folder, so an interrupted
run resumes where it stopped. The dataset uses the first n_trajectories eligible seeds in seed
order, which makes it independent of the number of workers and of interruptions.
"""

from __future__ import annotations

import json
import shutil
from collections import Counter
from dataclasses import asdict, dataclass
from functools import partial
from pathlib import Path

import cv2
import numpy as np
from omegaconf import OmegaConf
from tqdm import tqdm

from mts.config.schema import RootConfig, read_config
from mts.pipeline.components import built
from mts.config.setting import data_setting
from mts.control.episode import StepRecord, observe_at, run_episode
from mts.control.methods import array_source, data_servo
from mts.control.stopping import FRUIT_LOST, WRONG_FRUIT
from mts.core.errors import UserError
from mts.core.files import write_bytes, write_text
from mts.geometry import Pose
from mts.pipeline.records import ended_on_another_fruit
from mts.sim.scenarios import eligibility, scene_for_seed
from mts.vision.segmentation import FruitSegmenter

TOO_SHORT = "too_short"
LOST_FRUIT = "lost_fruit"


@dataclass(frozen=True)
class StoredViews:
    """How one kind of recorded view is stored in a seed folder and copied into the dataset."""

    prefix: str  # image files <prefix>NNN.png in the seed folder
    arrays: str  # their poses, sizes, gradients and orientation deltas, one .npz
    folder: str  # the dataset folder's copies of the images


STEP_VIEWS = StoredViews("s", "steps.npz", "steps")  # the servo's steps
BEYOND_VIEWS = StoredViews("b", "beyond.npz", "beyond")  # dataset.beyond_best_view


def min_records(cfg: RootConfig) -> int:
    """Shortest trajectory (in recorded steps) the sampling rule can draw from: 30 for the paper."""
    return cfg.dataset.shortest_trajectory()


def seed_folder(work: Path, seed: int) -> Path:
    return work / "seeds" / f"{seed:07d}"


def record_candidate(cfg: RootConfig, seed: int, work: Path) -> dict:
    """Simulate one seed and store the result in work/seeds/<seed>/; reuse it if already there."""
    folder = seed_folder(work, seed)
    done = folder / "done.json"
    if done.exists():
        return json.loads(done.read_text())
    shutil.rmtree(folder, ignore_errors=True)  # a seed cut off half-way starts over
    folder.mkdir(parents=True)
    setting = data_setting(cfg)
    with scene_for_seed(setting, seed) as scene:
        segmenter = FruitSegmenter(setting.segmentation)
        reason, occlusion = eligibility(cfg, scene, segmenter)
        summary = {"seed": seed, "reason": reason, "start_occlusion": occlusion, "steps": 0}
        if reason is None:
            result = run_episode(scene.render, data_servo(cfg), scene.layout.start, setting.controller, cfg.camera,
                                 keep_images=True)
            records = result.records
            summary.update(steps=result.steps, stop_reason=result.stop_reason)
            if result.stop_reason == FRUIT_LOST:
                summary["reason"] = LOST_FRUIT
            elif ended_on_another_fruit(scene, result, segmenter):  # its labels lead to that fruit
                summary["reason"] = WRONG_FRUIT
            elif len(records) < min_records(cfg):
                summary["reason"] = TOO_SHORT
            else:
                store_records(records, folder, STEP_VIEWS)
                if cfg.dataset.beyond_best_view:
                    beyond = views_beyond_best(cfg, scene, result.final_pose)
                    store_records(beyond, folder, BEYOND_VIEWS)
                    summary["beyond_views"] = len(cfg.dataset.beyond_best_view)  # rendered, kept or not
    write_text(json.dumps(summary, sort_keys=True), done)
    return summary


def store_records(records: list[StepRecord], folder: Path, views: StoredViews) -> None:
    """Each record's reference image as <prefix>NNN.png and its pose, size, gradient and
    orientation delta in one .npz."""
    for n, rec in enumerate(records):
        ok, png = cv2.imencode(".png", cv2.cvtColor(rec.image, cv2.COLOR_RGB2BGR))
        write_bytes(png.tobytes(), folder / f"{views.prefix}{n:03d}.png")
    np.savez(folder / views.arrays,
             position=np.array([r.pose.position for r in records]),
             quaternion=np.array([r.pose.quaternion_xyzw() for r in records]),
             fruit_size=np.array([r.fruit_size for r in records]),
             grad=np.array([r.grad for r in records]),
             drot=np.array([r.rotation[:2] for r in records]))


def views_beyond_best(cfg: RootConfig, scene, best: Pose) -> list[StepRecord]:
    """The array's observations past 3DMTS's best view: the camera moved by each of
    dataset.beyond_best_view along its optical axis. 3DMTS never goes there, so without these
    views a CNN never sees the gradient point back (docs/overshoot.md). Views that lose the
    fruit are left out."""
    setting = data_setting(cfg)
    source = array_source(cfg, setting.segmentation, setting.controller)
    records = []
    for offset in cfg.dataset.beyond_best_view:
        pose = best.moved(np.array([0.0, 0.0, offset]), np.zeros(3))
        record = observe_at(scene.render, source, pose, len(records), setting.controller, cfg.camera,
                            keep_image=True).record
        if record.grad is not None:
            records.append(record)
    return records


DATA_RECORD = "config.yaml"  # in the work folder: the config this build runs, all a seed's task builds from


def write_data_record(cfg: RootConfig, work: Path) -> None:
    """The build's config, as validated, in its work folder: what each worker, local or remote,
    reads once (a job carries the folder and a seed, nothing else)."""
    write_text(OmegaConf.to_yaml(OmegaConf.create(asdict(cfg))), work / DATA_RECORD)


_worker: RootConfig | None = None  # a data worker's config, read once from the work folder


def _start_data_worker(work: Path) -> None:
    global _worker
    path = work / DATA_RECORD
    try:
        record = OmegaConf.load(path)
    except (OSError, ValueError) as err:
        raise UserError(f"{path}: not the data build's config ({str(err).splitlines()[0]})") from None
    _worker = built(read_config(record))  # the parent validated it


def _record_job(seed: int, work: Path) -> dict:
    return record_candidate(_worker, seed, work)


class SeedSelector:
    """Tracks results by seed and knows when the seed-ordered prefix holds enough eligible ones."""

    def __init__(self, cfg: RootConfig, bar: tqdm) -> None:
        self.first, self.target, self.bar = cfg.dataset.seed, cfg.dataset.n_trajectories, bar
        self.limit = self.first + cfg.trials.max_candidates
        self.results: dict[int, dict] = {}
        self.next_seed = self.first  # next seed to hand out
        self._scanned = self.first  # results before this seed are counted
        self.chosen: list[dict] = []
        self.skipped: Counter = Counter()

    def take_seed(self) -> int | None:
        """The next candidate seed, None once all trials.max_candidates are handed out."""
        if self.next_seed >= self.limit:
            return None
        self.next_seed += 1
        return self.next_seed - 1

    def too_few(self) -> UserError:
        """Every candidate ran and the prefix still lacks trajectories (whatever the workers)."""
        return UserError(
            f"only {len(self.chosen)} of {self.target} eligible trajectories among "
            f"trials.max_candidates={self.limit - self.first} seeds (skipped: {dict(self.skipped)}); "
            "raise trials.max_candidates or check the scene sizes")

    def add(self, summary: dict) -> None:
        self.results[summary["seed"]] = summary
        while not self.done and self._scanned in self.results:
            result = self.results[self._scanned]
            if result["reason"] is None:
                self.chosen.append(result)
                self.bar.update(1)
            else:
                self.skipped[result["reason"]] += 1
            self._scanned += 1
            self.bar.set_postfix(skipped=sum(self.skipped.values()))

    @property
    def done(self) -> bool:
        return len(self.chosen) >= self.target

    def scanned(self) -> list[dict]:
        """Summaries of the seed-ordered prefix that made the dataset (workers' extras excluded)."""
        return [self.results[seed] for seed in range(self.first, self._scanned)]


def simulate(cfg: RootConfig, work: Path) -> SeedSelector:
    """Run candidate seeds until enough eligible trajectories are stored in `work`."""
    bar = tqdm(total=cfg.dataset.n_trajectories, desc="eligible trajectories", unit="traj",
               disable=not cfg.progress, dynamic_ncols=True)
    selector = SeedSelector(cfg, bar)
    try:
        write_data_record(cfg, work)
        with cfg.executor.pool(cfg.dataset.workers, cfg.trials.max_candidates, _start_data_worker, (work,)) as pool:
            pending = set()
            while not selector.done:
                while len(pending) < pool.workers and (seed := selector.take_seed()) is not None:
                    pending.add(pool.submit(partial(record_candidate, cfg), seed, work) if pool.inline
                                else pool.submit(_record_job, seed, work))
                if not pending:  # the last candidates are counted before this is decided
                    raise selector.too_few()
                finished, pending = pool.wait_any(pending)
                for future in finished:
                    selector.add(future.result())
            for future in pending:
                future.cancel()
    finally:
        bar.close()
    return selector
