"""`+experiment=baseline_3dmts`: the 9-camera 3DMTS baseline on N eligible random scenes."""

from __future__ import annotations

import logging
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from mts.experiments.episode import run_episode
from mts.experiments.outputs import write_csv
from mts.experiments.trials import array_source, eligible_trials, timing_rows, trajectory_rows, trial_row
from mts.schema import RootConfig

log = logging.getLogger(__name__)


def run_baseline(cfg: RootConfig, out_dir: Path) -> float:
    """Run 3DMTS on `trials.n_trials` eligible scenes; write CSVs and the figure. Returns mean steps."""
    source = array_source(cfg)
    skipped: Counter = Counter()
    trials, trajectories, timings = [], [], []
    bar = tqdm(total=cfg.trials.n_trials, desc="3DMTS trials", unit="trial", disable=not cfg.progress)
    for trial in eligible_trials(cfg, cfg.trials.seed, skipped, cfg.trials.n_trials):
        with trial.scene as scene:
            result = run_episode(scene, source, scene.layout.start, cfg.controller, cfg.camera,
                                 cfg.controller.grad_window)
            trials.append(trial_row(trial, result, scene.occlusion(result.final_pose)))
        trajectories += trajectory_rows(trial.index, result)
        timings += timing_rows(trial.index, result)
        bar.update(1)
        bar.set_postfix(skipped=sum(skipped.values()))
    bar.close()

    trials_df = pd.DataFrame(trials)
    write_csv(trials_df, out_dir / "trials.csv")
    write_csv(trajectories, out_dir / "trajectories.csv")
    write_csv(timings, out_dir / "timings.csv")
    from mts.analysis.baseline_figure import draw_baseline_figure  # matplotlib only when needed

    draw_baseline_figure(out_dir)
    log.info(summary(trials_df, pd.DataFrame(timings), skipped))
    log.info("outputs in %s", out_dir)
    return float(trials_df["steps"].mean())


def summary(trials: pd.DataFrame, timings: pd.DataFrame, skipped: Counter) -> str:
    step_ms = timings[timings["stage"] == "total"]["ms"]
    reasons = ", ".join(f"{k} {v}" for k, v in trials["stop_reason"].value_counts().sort_index().items())
    lines = [
        f"{len(trials)} eligible trials; skipped {dict(sorted(skipped.items())) or 'none'}",
        f"steps        mean {trials.steps.mean():.1f}  min {trials.steps.min()}  max {trials.steps.max()}",
        f"start size   mean {100 * trials.start_size.mean():.2f} %  range {100 * trials.start_size.min():.2f}"
        f"-{100 * trials.start_size.max():.2f} %",
        f"final size   mean {100 * trials.final_size.mean():.2f} %  range {100 * trials.final_size.min():.2f}"
        f"-{100 * trials.final_size.max():.2f} %",
        f"occlusion    start mean {100 * trials.start_occlusion.mean():.1f} %; final <= 5 % in "
        f"{int((trials.final_occlusion <= 0.05).sum())} of {len(trials)}",
        f"stopped by   {reasons}",
        f"step time    mean {step_ms.mean():.1f} ms (median {np.median(step_ms):.1f} ms)",
    ]
    return "summary\n  " + "\n  ".join(lines)
