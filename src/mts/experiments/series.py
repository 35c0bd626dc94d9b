"""The evaluation series of paper section 4: `+experiment=table3_series1` / `table3_series2`.

Pipeline: dataset (cached) -> trained model (cached) -> evaluation. Each eligible evaluation
scene runs the 3DMTS baseline and Deep-3DMTS from the identical start. Outputs in the run
folder: trials.csv, trajectories.csv, timings.csv, start_images/, table3.csv/.md,
table3_vs_paper.md, summary.json, stages.json and the series' figures (drawn from those files).
"""

from __future__ import annotations

import json
import logging
import time
from collections import Counter
from dataclasses import replace
from pathlib import Path

import cv2
import pandas as pd
from tqdm import tqdm

from mts.experiments.episode import run_episode
from mts.experiments.outputs import write_csv, write_text
from mts.experiments.trials import compared_methods, eligible_trials, timing_rows, trajectory_rows, trial_row
from mts.schema import RootConfig

log = logging.getLogger(__name__)


def resolve_checkpoint(cfg: RootConfig, stages: dict) -> Path:
    if cfg.evaluation.checkpoint is not None:
        log.info("stages dataset and train: skipped, evaluating checkpoint %s", cfg.evaluation.checkpoint)
        return Path(cfg.evaluation.checkpoint)
    from mts.experiments.finetune import ensure_model

    model_dir, _ = ensure_model(cfg, stages)
    return model_dir / "checkpoints" / "best.ckpt"


def training_seeds(run_config: dict, cache_dir: Path) -> set[int]:
    """Scene seeds of the data the model was trained on (from the checkpoint, else its dataset)."""
    if "dataset_scene_seeds" in run_config:
        return set(run_config["dataset_scene_seeds"])
    meta = cache_dir / "datasets" / run_config["dataset_fingerprint"] / "dataset.json"
    if not meta.exists():
        raise RuntimeError("cannot check evaluation seeds against the training data: the checkpoint "
                           f"names no scene seeds and its dataset {meta.parent} is not in the cache")
    return set(json.loads(meta.read_text())["scene_seeds"])


def resolve_device(choice: str) -> str:
    import torch

    if choice == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    return choice


def run_series(cfg: RootConfig, out_dir: Path) -> float:
    from mts.models.predictor import CnnPredictor

    stages: dict = {}
    checkpoint = resolve_checkpoint(cfg, stages)
    predictor = CnnPredictor(checkpoint, resolve_device(cfg.evaluation.device))
    forbidden = training_seeds(predictor.run_config, Path(cfg.paths.cache_dir))
    methods = compared_methods(cfg, predictor)

    log.info("stage evaluate: %s, %d trials from seed %d, start offset %s m", cfg.evaluation.series,
             cfg.trials.n_trials, cfg.trials.seed, list(cfg.evaluation.start_offset))
    # The evaluation scenes may start elsewhere than the training data did (Series 2).
    cfg = replace(cfg, scene=replace(cfg.scene, start_offset=list(cfg.evaluation.start_offset)))
    t0 = time.perf_counter()
    (out_dir / "start_images").mkdir(exist_ok=True)
    skipped: Counter = Counter()
    trials, trajectories, timings = [], [], []
    bar = tqdm(total=cfg.trials.n_trials, desc=f"{cfg.evaluation.series} trials", unit="trial",
               disable=not cfg.progress)
    for trial in eligible_trials(cfg, cfg.trials.seed, skipped, cfg.trials.n_trials):
        with trial.scene as scene:
            if scene.layout.seed in forbidden:
                raise RuntimeError(f"evaluation scene seed {scene.layout.seed} was used to make the training "
                                   "data; choose trials.seed outside the dataset's seeds")
            start = scene.layout.start
            cv2.imwrite(str(out_dir / "start_images" / f"trial_{trial.index:02d}.png"),
                        cv2.cvtColor(scene.render(start), cv2.COLOR_RGB2BGR))
            for source, window in methods:
                result = run_episode(scene, source, start, cfg.controller, cfg.camera, window)
                trials.append(trial_row(trial, result, scene.occlusion(result.final_pose)))
                trajectories += trajectory_rows(trial.index, result)
                timings += timing_rows(trial.index, result)
        bar.update(1)
    bar.close()
    stages["evaluate"] = {"seconds": time.perf_counter() - t0, "cache_hit": False}

    trials_df = pd.DataFrame(trials)
    write_csv(trials_df, out_dir / "trials.csv")
    write_csv(trajectories, out_dir / "trajectories.csv")
    write_csv(timings, out_dir / "timings.csv")
    settings = {"series": cfg.evaluation.series, "checkpoint": str(checkpoint.resolve()),
                "pretrained": predictor.run_config["pretrained"], "precision": predictor.run_config["precision"],
                "renderer": cfg.renderer.backend, "first_seed": cfg.trials.seed, "skipped": dict(skipped),
                "start_offset": list(cfg.evaluation.start_offset),
                "examples": list(cfg.evaluation.examples)}
    write_text(json.dumps(settings, indent=2) + "\n", out_dir / "settings.json")

    from mts.analysis.series_report import write_series_outputs

    summary = write_series_outputs(out_dir)
    write_text(json.dumps(stages, indent=2) + "\n", out_dir / "stages.json")
    log.info("stage times: %s", ", ".join(f"{k} {v['seconds']:.0f} s ({'cache hit' if v['cache_hit'] else 'ran'})"
                                          for k, v in stages.items()))
    log.info("outputs in %s", out_dir)
    return float(summary["deep_3dmts"]["final_position_delta_mm_mean"])
