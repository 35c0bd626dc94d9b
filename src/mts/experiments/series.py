"""The evaluation series of paper section 4: `+experiment=table3_series1` / `table3_series2`.

Pipeline: dataset (cached) -> trained model (cached) -> evaluation. Each eligible evaluation
scene runs the 3DMTS baseline and Deep-3DMTS from the identical start. Outputs in the run
folder: trials.csv, trajectories.csv, timings.csv, start_images/, table3.csv/.md,
table3_vs_paper.md, summary.json, stages.json and the series' figures (drawn from those files).
"""

from __future__ import annotations

import json
import logging
import os
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import replace
from multiprocessing import get_context
from pathlib import Path

import cv2
import pandas as pd
from tqdm import tqdm

from mts.experiments.episode import run_episode
from mts.experiments.outputs import write_csv, write_text
from mts.experiments.trials import (Trial, TrialSpec, compared_methods, eligible_specs, eligible_trials,
                                   timing_rows, trajectory_rows, trial_row)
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


def trial_workers(cfg: RootConfig, device: str, n_trials: int) -> int:
    """Processes for the trials: evaluation.workers, where 0 = one per CPU core (1 with a GPU,
    which the processes would only share), never more than there are trials."""
    workers = cfg.evaluation.workers or (1 if device == "cuda" else os.cpu_count() or 1)
    return max(1, min(workers, n_trials))


def evaluate_trial(cfg: RootConfig, methods: list, trial: Trial, out_dir: Path) -> tuple[list, list, list]:
    """Both methods from the trial's start: its trials.csv, trajectories.csv and timings.csv rows.
    Writes the start image and closes the trial's scene."""
    rows, trajectories, timings = [], [], []
    with trial.scene as scene:
        start = scene.layout.start
        cv2.imwrite(str(out_dir / "start_images" / f"trial_{trial.index:02d}.png"),
                    cv2.cvtColor(scene.render(start), cv2.COLOR_RGB2BGR))
        for source, window in methods:
            result = run_episode(scene, source, start, cfg.controller, cfg.camera, window)
            rows.append(trial_row(trial, result, scene.occlusion(result.final_pose)))
            trajectories += trajectory_rows(trial.index, result)
            timings += timing_rows(trial.index, result)
    return rows, trajectories, timings


_worker: tuple[RootConfig, list] | None = None  # a trial worker's config and methods, set up once


def _start_trial_worker(cfg: RootConfig, checkpoint: Path, device: str, threads: int) -> None:
    import torch

    from mts.models.predictor import CnnPredictor

    global _worker
    # A share of the cores each. The CNN's outputs did not change with its thread count here
    # (tested: two one-thread workers give the serial run's bytes).
    torch.set_num_threads(threads)
    _worker = cfg, compared_methods(cfg, CnnPredictor(checkpoint, device))


def _trial_job(spec: TrialSpec, out_dir: Path) -> tuple[list, list, list]:
    cfg, methods = _worker
    return evaluate_trial(cfg, methods, spec.build(cfg), out_dir)


def evaluate_trials(cfg: RootConfig, predictor, checkpoint: Path, device: str, forbidden: set[int],
                    skipped: Counter, out_dir: Path) -> list[tuple[list, list, list]]:
    """Each eligible trial's rows, in trial order, run here or in worker processes (the scenes
    are independent: the same rows either way)."""
    n_trials = cfg.trials.n_trials
    bar = tqdm(total=n_trials, desc=f"{cfg.evaluation.series} trials", unit="trial", disable=not cfg.progress)
    workers = trial_workers(cfg, device, n_trials)
    try:
        if workers == 1:
            methods = compared_methods(cfg, predictor)
            results = []
            for trial in eligible_trials(cfg, cfg.trials.seed, skipped, n_trials, forbidden):
                results.append(evaluate_trial(cfg, methods, trial, out_dir))
                bar.update(1)
            return results
        import torch

        specs = eligible_specs(cfg, cfg.trials.seed, skipped, n_trials, forbidden)
        threads = max(1, torch.get_num_threads() // workers)
        with ProcessPoolExecutor(workers, mp_context=get_context("spawn"), initializer=_start_trial_worker,
                                 initargs=(cfg, checkpoint, device, threads)) as pool:
            futures = [pool.submit(_trial_job, spec, out_dir) for spec in specs]
            for _ in as_completed(futures):
                bar.update(1)
            return [future.result() for future in futures]
    finally:
        bar.close()


def run_series(cfg: RootConfig, out_dir: Path) -> float:
    from mts.models.predictor import CnnPredictor

    stages: dict = {}
    checkpoint = resolve_checkpoint(cfg, stages)
    device = resolve_device(cfg.evaluation.device)
    predictor = CnnPredictor(checkpoint, device)
    forbidden = training_seeds(predictor.run_config, Path(cfg.paths.cache_dir))

    log.info("stage evaluate: %s, %d trials from seed %d, start offset %s m", cfg.evaluation.series,
             cfg.trials.n_trials, cfg.trials.seed, list(cfg.evaluation.start_offset))
    # The evaluation scenes may start elsewhere than the training data did (Series 2).
    cfg = replace(cfg, scene=replace(cfg.scene, start_offset=list(cfg.evaluation.start_offset)))
    t0 = time.perf_counter()
    (out_dir / "start_images").mkdir(exist_ok=True)
    skipped: Counter = Counter()
    trials, trajectories, timings = [], [], []
    for rows, trajectory, timing in evaluate_trials(cfg, predictor, checkpoint, device, forbidden, skipped,
                                                    out_dir):
        trials += rows
        trajectories += trajectory
        timings += timing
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
