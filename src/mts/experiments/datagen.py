"""Training data from 3DMTS trajectories (paper section 3.1): `+experiment=datagen`.

Candidate scene seeds dataset.seed, dataset.seed + 1, ... are simulated (in worker processes if
asked) and each finished seed is stored at once in the cache entry's partial folder, so an
interrupted run resumes where it stopped. The dataset uses the first n_trajectories eligible
seeds in seed order, which makes it independent of the number of workers and of interruptions.

Dataset folder:
  images/NNNNN.png     the reference image of each sample (lossless PNG)
  samples.csv          one row per sample: ids, step, split, image, gradient, orientation delta,
                       fruit size and the reference camera pose
  steps/TTT_SSS.png    every step's reference image of every trajectory
  trajectories.csv     every step of every trajectory (resample without the simulator)
  dataset_preview.png  a grid of samples with their gradients
  dataset.json         config, fingerprint, counts, skips, version, renderer (written last)
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import time
from collections import Counter
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict
from multiprocessing import get_context
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
from tqdm import tqdm

import mts
from mts.experiments.cache import CacheEntry, fingerprint
from mts.experiments.episode import run_episode
from mts.experiments.outputs import write_csv, write_text
from mts.experiments.trials import NOT_OCCLUDED, array_source, eligibility, scene_for_seed
from mts.schema import RootConfig
from mts.vision.segmentation import FruitSegmenter

log = logging.getLogger(__name__)

FORMAT_VERSION = 1  # bump when the folder layout or the sampling rule changes
TOO_SHORT = "too_short"
LOST_FRUIT = "lost_fruit"


def content_config(cfg: RootConfig) -> dict:
    """Every config value that changes the dataset's bytes (not workers, not progress)."""
    content = {name: asdict(getattr(cfg, name))
               for name in ("scene", "camera", "renderer", "segmentation", "controller", "dataset")}
    content["dataset"].pop("workers")
    content["eligibility"] = {"min_occlusion": cfg.trials.min_occlusion, "max_occlusion": cfg.trials.max_occlusion}
    return content


def dataset_fingerprint(cfg: RootConfig) -> str:
    return fingerprint({"format": FORMAT_VERSION, **content_config(cfg)})


# -- one candidate seed (runs in a worker process) ----------------------------------------
def record_candidate(cfg: RootConfig, seed: int, work: Path) -> dict:
    """Simulate one seed and store the result in work/seeds/<seed>/; reuse it if already there."""
    folder = work / "seeds" / f"{seed:07d}"
    done = folder / "done.json"
    if done.exists():
        return json.loads(done.read_text())
    shutil.rmtree(folder, ignore_errors=True)  # a seed cut off half-way starts over
    folder.mkdir(parents=True)
    with scene_for_seed(cfg, seed) as scene:
        reason, occlusion = eligibility(cfg, scene, FruitSegmenter(cfg.segmentation))
        summary = {"seed": seed, "reason": reason, "start_occlusion": occlusion, "steps": 0}
        if reason is None:
            result = run_episode(scene, array_source(cfg), scene.layout.start, cfg.controller, cfg.camera,
                                 cfg.controller.grad_window, keep_images=True)
            records = result.records
            summary.update(steps=result.steps, stop_reason=result.stop_reason)
            if result.stop_reason == "fruit_lost":
                summary["reason"] = LOST_FRUIT
            elif len(records) < min_records(cfg):
                summary["reason"] = TOO_SHORT
            else:
                for rec in records:
                    _write_png(folder / f"s{rec.step:03d}.png", rec.image)
                np.savez(folder / "steps.npz",
                         position=np.array([r.pose.position for r in records]),
                         quaternion=np.array([r.pose.quaternion_xyzw() for r in records]),
                         fruit_size=np.array([r.fruit_size for r in records]),
                         grad=np.array([r.grad for r in records]),
                         drot=np.array([r.rotation[:2] for r in records]))
    write_text(json.dumps(summary, sort_keys=True), done)
    return summary


def _record_job(args: tuple[RootConfig, int, Path]) -> dict:
    return record_candidate(*args)


def _write_png(path: Path, rgb: np.ndarray) -> None:
    ok, data = cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    assert ok
    path.write_bytes(data.tobytes())


# -- choosing the seeds ---------------------------------------------------------------------
class _SeedSelector:
    """Tracks results by seed and knows when the seed-ordered prefix holds enough eligible ones."""

    def __init__(self, cfg: RootConfig, bar: tqdm) -> None:
        self.first, self.target, self.bar = cfg.dataset.seed, cfg.dataset.n_trajectories, bar
        self.limit = self.first + cfg.trials.max_candidates
        self.results: dict[int, dict] = {}
        self.next_seed = self.first  # next seed to hand out
        self._scanned = self.first  # results before this seed are counted
        self.chosen: list[dict] = []
        self.skipped: Counter = Counter()

    def take_seed(self) -> int:
        if self.next_seed >= self.limit:
            raise RuntimeError(
                f"only {len(self.chosen)} of {self.target} eligible trajectories among "
                f"{self.limit - self.first} seeds (skipped: {dict(self.skipped)}); "
                "raise trials.max_candidates or check the scene sizes")
        self.next_seed += 1
        return self.next_seed - 1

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
            self.bar.set_postfix(target=self.target, skipped=sum(self.skipped.values()))

    @property
    def done(self) -> bool:
        return len(self.chosen) >= self.target

    def scanned(self) -> list[dict]:
        """Summaries of the seed-ordered prefix that made the dataset (workers' extras excluded)."""
        return [self.results[seed] for seed in range(self.first, self._scanned)]


def simulate(cfg: RootConfig, work: Path) -> _SeedSelector:
    """Run candidate seeds until enough eligible trajectories are stored in `work`."""
    bar = tqdm(total=cfg.dataset.n_trajectories, desc="eligible trajectories", unit="traj",
               disable=not cfg.progress)
    selector = _SeedSelector(cfg, bar)
    workers = cfg.dataset.workers or os.cpu_count() or 1
    try:
        if workers == 1:
            while not selector.done:
                selector.add(record_candidate(cfg, selector.take_seed(), work))
        else:
            with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
                pending = set()
                while not selector.done:
                    while len(pending) < workers:
                        pending.add(pool.submit(_record_job, (cfg, selector.take_seed(), work)))
                    finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for future in finished:
                        selector.add(future.result())
                for future in pending:
                    future.cancel()
    finally:
        bar.close()
    return selector


# -- writing the dataset --------------------------------------------------------------------
def min_records(cfg: RootConfig) -> int:
    """Shortest trajectory (in recorded steps) the sampling rule can draw from: 30 for the paper."""
    d = cfg.dataset
    return max(d.samples_per_trajectory, d.early_steps[1] + d.n_middle + d.n_last)


def pick_sample_steps(n_records: int, cfg: RootConfig, rng: np.random.Generator) -> list[int]:
    """Record indices of one trajectory's samples (paper section 3.1): the first step, n_early
    drawn from the 1-based early window, n_middle drawn from between that window and the last
    n_last steps, and the last n_last."""
    d = cfg.dataset
    early_pool = np.arange(d.early_steps[0] - 1, d.early_steps[1])
    middle_pool = np.arange(d.early_steps[1], n_records - d.n_last)
    early = np.sort(rng.choice(early_pool, size=d.n_early, replace=False))
    middle = np.sort(rng.choice(middle_pool, size=d.n_middle, replace=False))
    return [0, *early.tolist(), *middle.tolist(), *range(n_records - d.n_last, n_records)]


def rendered_views(scanned: list[dict], n_cameras: int = 9) -> int:
    """Camera views the simulation rendered for these candidates: the start's occlusion (two
    mask renders), its segmentation (one more unless clearly not occluded), 9 per episode step."""
    views = 0
    for summary in scanned:
        views += 2 if summary["reason"] == NOT_OCCLUDED else 3
        if "stop_reason" in summary:  # an episode ran (eligible, too short or lost the fruit)
            views += n_cameras * (summary["steps"] + 1)
    return views


def assemble(cfg: RootConfig, work: Path, chosen: list[dict], skipped: Counter, key: str,
             rendered_views: int = 0) -> int:
    """Write images, CSVs, the preview and (last) dataset.json into `work`. Returns sample count."""
    for sub in ("images", "steps"):
        shutil.rmtree(work / sub, ignore_errors=True)
        (work / sub).mkdir()
    steps_rows, sample_rows = [], []
    for trajectory_id, summary in enumerate(chosen):
        seed = summary["seed"]
        source = work / "seeds" / f"{seed:07d}"
        data = np.load(source / "steps.npz")
        n_records = len(data["fruit_size"])
        rows = []
        for i in range(n_records):
            image = f"steps/{trajectory_id:03d}_{i:03d}.png"
            shutil.copyfile(source / f"s{i:03d}.png", work / image)
            rows.append({
                "trajectory_id": trajectory_id, "scene_seed": seed, "step": i, "image": image,
                "grad_x": data["grad"][i, 0], "grad_y": data["grad"][i, 1], "grad_z": data["grad"][i, 2],
                "drot_x": data["drot"][i, 0], "drot_y": data["drot"][i, 1], "fruit_size": data["fruit_size"][i],
                "x": data["position"][i, 0], "y": data["position"][i, 1], "z": data["position"][i, 2],
                "qx": data["quaternion"][i, 0], "qy": data["quaternion"][i, 1],
                "qz": data["quaternion"][i, 2], "qw": data["quaternion"][i, 3],
            })
        steps_rows += rows
        rng = np.random.default_rng(np.random.SeedSequence([cfg.dataset.seed, seed, 1]))
        for i in pick_sample_steps(n_records, cfg, rng):
            sample_id = len(sample_rows)
            image = f"images/{sample_id:05d}.png"
            shutil.copyfile(work / rows[i]["image"], work / image)
            sample_rows.append({"sample_id": sample_id, **rows[i], "image": image})
    samples = pd.DataFrame(sample_rows)
    samples.insert(4, "split", assign_splits(samples, cfg))
    write_csv(pd.DataFrame(steps_rows), work / "trajectories.csv")
    write_csv(samples, work / "samples.csv")
    from mts.analysis.dataset_preview import draw_dataset_preview

    draw_dataset_preview(work)
    counts = samples.split.value_counts()
    meta = {
        "fingerprint": key, "format": FORMAT_VERSION, "mts_version": mts.__version__,
        "renderer": cfg.renderer.backend, "image_size": cfg.camera.image_size,
        "n_trajectories": len(chosen), "n_samples": len(samples),
        "n_train": int(counts.get("train", 0)), "n_val": int(counts.get("val", 0)),
        "scene_seeds": [c["seed"] for c in chosen],
        "skipped": dict(sorted(skipped.items())),
        "rendered_views": rendered_views,
        "config": content_config(cfg),
    }
    write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n", work / "dataset.json")
    return len(samples)


def assign_splits(samples: pd.DataFrame, cfg: RootConfig) -> list[str]:
    """'train' / 'val' per sample: at random over samples (paper) or by whole trajectories."""
    rng = np.random.default_rng(np.random.SeedSequence([cfg.dataset.seed, 2]))
    if cfg.dataset.split_by == "sample":
        n_val = round(cfg.dataset.val_fraction * len(samples))
        val = set(rng.permutation(len(samples))[:n_val].tolist())
        return ["val" if i in val else "train" for i in range(len(samples))]
    ids = samples.trajectory_id.unique()
    n_val = max(1, round(cfg.dataset.val_fraction * len(ids)))
    val = set(rng.permutation(ids)[:n_val].tolist())
    return ["val" if t in val else "train" for t in samples.trajectory_id]


# -- the cached entry point -----------------------------------------------------------------
def ensure_dataset(cfg: RootConfig) -> tuple[Path, bool]:
    """The dataset folder for this config, built if needed. Returns (path, cache hit)."""
    key = dataset_fingerprint(cfg)
    entry = CacheEntry(Path(cfg.paths.cache_dir), "datasets", key)
    if entry.is_complete():
        return entry.final, True
    with entry.locked():
        if entry.is_complete():  # another process finished it while we waited
            return entry.final, True
        work = entry.start()
        resumed = len(list((work / "seeds").glob("*/done.json"))) if (work / "seeds").exists() else 0
        if resumed:
            log.info("resuming dataset %s: %d seeds already simulated", key, resumed)
        t0 = time.perf_counter()
        selector = simulate(cfg, work)
        n_samples = assemble(cfg, work, selector.chosen, selector.skipped, key,
                             rendered_views(selector.scanned()))
        wall = time.perf_counter() - t0
        final = entry.publish()
        shutil.rmtree(final / "seeds", ignore_errors=True)
        log.info("dataset %s: %d trajectories, %d samples, skipped %s; %.1f s, %.1f samples/s",
                 key, len(selector.chosen), n_samples, dict(sorted(selector.skipped.items())), wall,
                 n_samples / wall)
        return final, False


def run_datagen(cfg: RootConfig, out_dir: Path) -> float:
    t0 = time.perf_counter()
    path, hit = ensure_dataset(cfg)
    wall = time.perf_counter() - t0
    meta = json.loads((path / "dataset.json").read_text())
    shutil.copyfile(path / "dataset_preview.png", out_dir / "dataset_preview.png")
    summary = {"dataset": str(path.resolve()), "cache_hit": hit, "wall_s": wall,
               "samples_per_s": meta["n_samples"] / wall, **{k: meta[k] for k in (
                   "fingerprint", "n_trajectories", "n_samples", "n_train", "n_val", "skipped")}}
    write_text(json.dumps(summary, indent=2) + "\n", out_dir / "datagen.json")
    log.info("dataset %s (%s): %d trajectories, %d samples (%d train / %d val), skipped %s; "
             "wall %.1f s, %.1f samples/s", path.resolve(), "cache hit" if hit else "built", meta["n_trajectories"],
             meta["n_samples"], meta["n_train"], meta["n_val"], meta["skipped"], wall, summary["samples_per_s"])
    return float(meta["n_samples"])
