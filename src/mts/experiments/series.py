"""The evaluation series of paper section 4: `+experiment=table3_series1` / `table3_series2`.

Pipeline: dataset (cached) -> trained model (cached) -> evaluation. Each eligible evaluation
scene runs every method of evaluation.methods (the 3DMTS baseline and Deep-3DMTS by default)
from the identical start. Outputs in the run folder: trials.csv, trajectories.csv, timings.csv,
start_images/, table3.csv/.md, table3_vs_paper.md, summary.json, stages.json, settings.json,
methods.yaml (the method files as they ran), the series' figures (drawn from those files) and
videos/trial_NN.gif for evaluation.videos.
"""

from __future__ import annotations

import json
import logging
import math
import time
from collections import Counter
from pathlib import Path

import pandas as pd

from mts.config.schema import RootConfig
from mts.core.files import write_csv, write_text
from mts.core.checks import require
from mts.config.setting import evaluation_setting
from mts.experiments.runner import Runner, check_evaluated_trials
from mts.pipeline.evaluation import checkpoint_run_configs, evaluate_trials, forbidden_seeds, resolve_device
from mts.pipeline.methods import RunMethods, prepared_record, run_methods

log = logging.getLogger(__name__)


class SeriesRunner(Runner):
    makes_data = True

    def check(self, cfg: RootConfig, folders: list[Path]) -> None:
        n_trials = cfg.trials.n_trials
        for name in ("examples", "videos"):  # drawn in the series' figures and videos
            listed = list(getattr(cfg.evaluation, name))
            require(all(t < n_trials for t in listed), f"evaluation.{name}", listed,
                    f"must name trials of this run: indices below trials.n_trials={n_trials}")
        check_evaluated_trials(cfg)
        super().check(cfg, folders)

    def run(self, cfg: RootConfig, out_dir: Path) -> float:
        return run_series(cfg, out_dir)


def run_series(cfg: RootConfig, out_dir: Path) -> float:
    stages: dict = {}
    methods = run_methods(cfg, stages)
    device = resolve_device(cfg.evaluation.device)
    setting = evaluation_setting(cfg)
    built = methods.build(cfg, setting, device)  # a factory that fails, fails here, before any trial
    run_configs = checkpoint_run_configs(methods.networks())
    forbidden = forbidden_seeds(run_configs, Path(cfg.paths.cache_dir))

    log.info("stage evaluate: %s, %d trials from seed %d, start offset %s m, methods %s", cfg.evaluation.series,
             cfg.trials.n_trials, cfg.trials.seed, list(cfg.evaluation.start_offset),
             ", ".join(s.name for s in methods.specs))
    t0 = time.perf_counter()
    skipped: Counter = Counter()
    methods.write(out_dir)  # beside the record, what the trial workers read
    record = evaluate_trials(cfg, setting, built, device, forbidden, skipped, out_dir)
    stages["evaluate"] = {"seconds": time.perf_counter() - t0, "cache_hit": False}

    write_csv(pd.DataFrame(record.trials), out_dir / "trials.csv")
    write_csv(record.trajectories, out_dir / "trajectories.csv")
    write_csv(record.timings, out_dir / "timings.csv")
    write_csv(record.measures, out_dir / "trial_measures.csv")
    models = {}
    for name, checkpoint in methods.checkpoints.items():
        run_config = run_configs[name]
        models[name] = {"checkpoint": str(checkpoint.resolve()), "pretrained": run_config["pretrained"],
                        "precision": run_config["precision"], "dataset": run_config["dataset_fingerprint"],
                        "training_data": run_config.get("training_data")}
    settings = {"series": cfg.evaluation.series, "methods": [{"name": s.name, "label": s.label} for s in methods.specs],
                "reference": methods.reference, "models": models,
                "prepared": {name: prepared_record(value) for name, value in methods.prepared.items()},
                "renderer": cfg.renderer.backend, "first_seed": cfg.trials.seed, "skipped": dict(skipped),
                "start_offset": list(cfg.evaluation.start_offset), "examples": list(cfg.evaluation.examples)}
    write_text(json.dumps(settings, indent=2) + "\n", out_dir / "settings.json")

    from mts.analysis.series_report import write_series_outputs

    summary = write_series_outputs(out_dir)
    evaluated = {row["trial"] for row in record.trials}
    videos = [t for t in cfg.evaluation.videos if t in evaluated]
    if videos:
        from mts.pipeline.videos import write_videos

        write_videos(cfg, out_dir, videos)
    write_text(json.dumps(stages, indent=2) + "\n", out_dir / "stages.json")
    from mts.pipeline.training import model_figures

    for name, checkpoint in methods.checkpoints.items():  # a sweep gathers them beside the trials' figures
        figures = model_figures(checkpoint.parent.parent)  # none for a checkpoint from elsewhere
        if figures is not None:
            write_text(json.dumps(figures, indent=2) + "\n", out_dir / model_file(name, methods))
    log.info("stage times: %s", ", ".join(f"{k} {v['seconds']:.0f} s ({'cache hit' if v['cache_hit'] else 'ran'})"
                                          for k, v in stages.items()))
    log.info("outputs in %s", out_dir)
    return float(summary[methods.compared[0].name]["final_position_delta_mm_mean"]) if methods.compared else math.nan


def model_file(name: str, methods: RunMethods) -> str:
    """model.json for the first learned method (the paper's one model), model_<name>.json for the others."""
    return "model.json" if name == next(iter(methods.checkpoints)) else f"model_{name}.json"

