"""`+experiment=baseline_3dmts`: the reference method (the 9-camera 3DMTS baseline) alone on N
eligible random scenes."""

from __future__ import annotations

import json
import logging
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from mts.config.schema import RootConfig
from mts.config.setting import data_setting
from mts.core.files import write_csv, write_text
from mts.experiments.runner import Runner, check_in_sight
from mts.pipeline.methods import run_methods
from mts.pipeline.records import TrialRecord, run_trial
from mts.sim.scenarios import eligible_trials

log = logging.getLogger(__name__)


class BaselineRunner(Runner):
    def check(self, cfg: RootConfig, folders: list[Path]) -> None:
        check_in_sight(data_setting(cfg), cfg.trials.seed, "scene")  # its trials are drawn where the data is

    def run(self, cfg: RootConfig, out_dir: Path) -> float:
        return run_baseline(cfg, out_dir)


def run_baseline(cfg: RootConfig, out_dir: Path) -> float:
    """Run the reference method (evaluation.reference, 3DMTS by default) on `trials.n_trials`
    eligible scenes; write CSVs, summary.json and the figure. Returns mean steps."""
    run = run_methods(cfg, {}, key="evaluation.reference")
    # The run's own scene and starts (scene.start_offset): the baseline studies 3DMTS where its
    # training data is made, not in the evaluation's setting.
    setting = data_setting(cfg)
    methods = run.build(cfg, setting, "cpu")
    skipped: Counter = Counter()
    record = TrialRecord()
    bar = tqdm(total=cfg.trials.n_trials, desc=f"{methods[0].label} trials", unit="trial", disable=not cfg.progress,
               dynamic_ncols=True)
    for trial in eligible_trials(cfg, setting, cfg.trials.seed, skipped, cfg.trials.n_trials):
        with trial.scene:
            record.extend(run_trial(cfg, setting, trial, methods))
        bar.update(1)
        bar.set_postfix(skipped=sum(skipped.values()))
    bar.close()

    trials_df = pd.DataFrame(record.trials)
    write_csv(trials_df, out_dir / "trials.csv")
    write_csv(record.trajectories, out_dir / "trajectories.csv")
    write_csv(record.timings, out_dir / "timings.csv")
    write_csv(record.measures, out_dir / "trial_measures.csv")
    from mts.analysis.baseline_figure import draw_baseline_figure  # matplotlib only when needed
    from mts.analysis.series_report import method_summary

    draw_baseline_figure(out_dir, methods[0].name)
    write_text(json.dumps(method_summary(trials_df), indent=2) + "\n", out_dir / "summary.json")
    log.info(summary(trials_df, pd.DataFrame(record.timings), skipped))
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
