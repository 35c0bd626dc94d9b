"""Writing the dataset folder from the simulated seeds: sampling rule, splits, CSVs, preview.

Dataset folder:
  images/NNNNN.png     the reference image of each sample (lossless PNG)
  samples.csv          one row per sample: ids, step, split, image, gradient, orientation delta,
                       fruit size and the reference camera pose
  steps/TTT_SSS.png    every step's reference image of every trajectory
  beyond/TTT_KKK.png   with dataset.beyond_best_view: the views past each trajectory's best view
                       (samples.csv then has a `beyond` column; their steps continue the trajectory's)
  trajectories.csv     every step of every trajectory (resample without the simulator)
  dataset_preview.png  a grid of samples with their gradients
  dataset.json         config, fingerprint, counts, skips, version, renderer (written last)
"""

from __future__ import annotations

import json
import shutil
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd

import mts
from mts.config.schema import RootConfig
from mts.core.files import write_csv, write_text
from mts.pipeline.dataset_simulation import BEYOND_VIEWS, STEP_VIEWS, StoredViews, seed_folder
from mts.sim.scenarios import NOT_OCCLUDED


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
    """Full-size camera views rendered for these candidates: the start's occlusion (two
    ground-truth renders), its segmentation (one more unless clearly not occluded) and 9 per
    episode step."""
    views = 0
    for summary in scanned:
        views += 2 if summary["reason"] == NOT_OCCLUDED else 3
        if "stop_reason" in summary:  # an episode ran (eligible, too short or lost the fruit)
            views += n_cameras * (summary["steps"] + 1 + summary.get("beyond_views", 0))
    return views


def assign_splits(samples: pd.DataFrame, cfg: RootConfig) -> list[str]:
    """'train' / 'val' per sample: at random over samples (paper) or by whole trajectories."""
    rng = np.random.default_rng(np.random.SeedSequence([cfg.dataset.seed, 2]))
    if cfg.dataset.split_by == "sample":
        n_val = cfg.dataset.val_count(len(samples))
        val = set(rng.permutation(len(samples))[:n_val].tolist())
        return ["val" if i in val else "train" for i in range(len(samples))]
    ids = samples.trajectory_id.unique()
    n_val = cfg.dataset.val_count(len(ids))
    val = set(rng.permutation(ids)[:n_val].tolist())
    return ["val" if t in val else "train" for t in samples.trajectory_id]


def _stored_rows(trajectory_id: int, seed: int, source: Path, target: Path,
                 views: StoredViews = STEP_VIEWS) -> list[dict]:
    """Every stored view of one kind of one trajectory (its steps, or its views beyond the best
    view), the images copied into target/<views.folder>/; none where the seed stored none."""
    if not (source / views.arrays).exists():
        return []
    data = np.load(source / views.arrays)
    rows = []
    for i in range(len(data["fruit_size"])):
        image = f"{views.folder}/{trajectory_id:03d}_{i:03d}.png"
        shutil.copyfile(source / f"{views.prefix}{i:03d}.png", target / image)
        rows.append({
            "trajectory_id": trajectory_id, "scene_seed": seed, "step": i, "image": image,
            "grad_x": data["grad"][i, 0], "grad_y": data["grad"][i, 1], "grad_z": data["grad"][i, 2],
            "drot_x": data["drot"][i, 0], "drot_y": data["drot"][i, 1], "fruit_size": data["fruit_size"][i],
            "x": data["position"][i, 0], "y": data["position"][i, 1], "z": data["position"][i, 2],
            "qx": data["quaternion"][i, 0], "qy": data["quaternion"][i, 1],
            "qz": data["quaternion"][i, 2], "qw": data["quaternion"][i, 3],
        })
    return rows


def assemble(cfg: RootConfig, work: Path, target: Path, chosen: list[dict], skipped: Counter,
             meta: dict) -> int:
    """Write images, CSVs, the preview and (last) dataset.json into `target` from the seeds in
    `work`; `meta` goes into dataset.json. Returns the sample count."""
    beyond = cfg.dataset.beyond_best_view
    for sub in ("images", STEP_VIEWS.folder, *([BEYOND_VIEWS.folder] if beyond else [])):
        shutil.rmtree(target / sub, ignore_errors=True)
        (target / sub).mkdir()
    steps_rows, sample_rows = [], []
    for trajectory_id, summary in enumerate(chosen):
        seed = summary["seed"]
        rows = _stored_rows(trajectory_id, seed, seed_folder(work, seed), target)
        steps_rows += rows
        rng = np.random.default_rng(np.random.SeedSequence([cfg.dataset.seed, seed, 1]))
        picked = [rows[i] for i in pick_sample_steps(len(rows), cfg, rng)]
        if beyond:  # every view past the best one, after the trajectory's own samples
            picked = [{**row, "beyond": False} for row in picked] + [
                {**row, "step": len(rows) + row["step"], "beyond": True}
                for row in _stored_rows(trajectory_id, seed, seed_folder(work, seed), target, BEYOND_VIEWS)]
        for row in picked:
            sample_id = len(sample_rows)
            image = f"images/{sample_id:05d}.png"
            shutil.copyfile(target / row["image"], target / image)
            sample_rows.append({"sample_id": sample_id, **row, "image": image})
    samples = pd.DataFrame(sample_rows)
    samples.insert(4, "split", assign_splits(samples, cfg))
    write_csv(pd.DataFrame(steps_rows), target / "trajectories.csv")
    write_csv(samples, target / "samples.csv")
    from mts.analysis.dataset_preview import draw_dataset_preview

    draw_dataset_preview(target)
    counts = samples.split.value_counts()
    meta = {
        **meta, "mts_version": mts.__version__, "renderer": cfg.renderer.backend,
        "image_size": cfg.camera.image_size, "n_trajectories": len(chosen), "n_samples": len(samples),
        "n_train": int(counts.get("train", 0)), "n_val": int(counts.get("val", 0)),
        "scene_seeds": [c["seed"] for c in chosen], "skipped": dict(sorted(skipped.items())),
    }
    write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n", target / "dataset.json")
    return len(samples)
