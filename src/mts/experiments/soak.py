"""The soak (`+experiment=soak`): the run's methods on soak.episodes fresh scenes in one process,
to show that nothing builds up over a long run.

After every episode (its scene closed) it records the process's resident memory, open file
descriptors and live pybullet clients, and each method's median step time. Outputs: soak.csv
(one row per episode, rewritten every 50 episodes so an interrupted soak keeps its rows),
soak.md and summary.json (the targets and whether they hold) and the soak figure (PNG, PDF).
A soak measures one process, so it does not resume: a rerun starts over.
"""

from __future__ import annotations

import json
import logging
import statistics
from collections import Counter
from pathlib import Path

from tqdm import tqdm

from mts.config.schema import RootConfig
from mts.config.methods import methods_record
from mts.core.files import write_csv, write_text
from mts.core.resources import open_fds, resident_mb
from mts.config.setting import evaluation_setting
from mts.pipeline.evaluation import checkpoint_run_configs, forbidden_seeds, resolve_device
from mts.pipeline.methods import run_methods
from mts.pipeline.records import run_trial
from mts.sim.scenarios import eligible_trials
from mts.sim.world import live_clients
from mts.experiments.runner import Runner, check_evaluated_trials

log = logging.getLogger(__name__)

SAVE_EVERY = 50  # episodes between rewrites of soak.csv


def episode_row(episode: int, record) -> dict:
    row = {"episode": episode, "scene_seed": record.trials[0]["scene_seed"]}
    for trial in record.trials:
        row[f"{trial['method']}_steps"] = trial["steps"]
        row[f"{trial['method']}_final_occlusion"] = trial["final_occlusion"]
    step_ms: dict[str, list[float]] = {}  # method -> each step's whole time
    for timing in record.timings:
        if timing["stage"] == "total":
            step_ms.setdefault(timing["method"], []).append(timing["ms"])
    for method, times in step_ms.items():
        row[f"{method}_step_ms"] = statistics.median(times)
    return row


class SoakRunner(Runner):
    makes_data = True

    def check(self, cfg: RootConfig, folders: list[Path]) -> None:
        cfg.within_candidates(cfg.soak.episodes, "soak.episodes")  # each episode is a fresh eligible scene
        check_evaluated_trials(cfg)
        super().check(cfg, folders)

    def run(self, cfg: RootConfig, out_dir: Path) -> float:
        return run_soak(cfg, out_dir)


def run_soak(cfg: RootConfig, out_dir: Path) -> float:
    run = run_methods(cfg, {})
    forbidden = forbidden_seeds(checkpoint_run_configs(run.networks()), Path(cfg.paths.cache_dir))
    setting = evaluation_setting(cfg)
    methods = run.build(cfg, setting, resolve_device(cfg.evaluation.device))
    write_text(methods_record(run.specs, run.reference), out_dir / "methods.yaml")
    episodes = cfg.soak.episodes
    log.info("stage soak: %d episodes of %s in one process, scenes from seed %d",
             episodes, ", ".join(m.name for m in methods), cfg.trials.seed)
    rows: list[dict] = []
    skipped: Counter = Counter()
    bar = tqdm(total=episodes, desc="soak", unit="episode", disable=not cfg.progress, dynamic_ncols=True)
    try:
        for trial in eligible_trials(cfg, setting, cfg.trials.seed, skipped, episodes, forbidden):
            with trial.scene:
                record = run_trial(cfg, setting, trial, methods)
            row = episode_row(trial.index, record)
            row.update(rss_mb=resident_mb(), open_fds=open_fds(), pybullet_clients=live_clients())
            rows.append(row)
            bar.update(1)
            if len(rows) % SAVE_EVERY == 0:
                write_csv(rows, out_dir / "soak.csv")
    finally:
        bar.close()
        if rows:
            write_csv(rows, out_dir / "soak.csv")

    from mts.analysis.soak_report import write_soak_outputs

    summary = write_soak_outputs(out_dir, cfg.soak.warmup, cfg.soak.window, {m.name: m.label for m in methods})
    summary["skipped_seeds"] = dict(skipped)
    write_text(json.dumps(summary, indent=2, sort_keys=True) + "\n", out_dir / "summary.json")
    log.info("soak: memory %+.1f %% after episode %d, fds %s, clients %s, step-time drift %s",
             summary["memory_growth_pct"], cfg.soak.warmup, summary["open_fds"], summary["pybullet_clients"],
             ", ".join(f"{m} {d:+.1f} %" for m, d in summary["step_time_drift_pct"].items()))
    log.info("outputs in %s", out_dir)
    return float(summary["memory_growth_pct"])
