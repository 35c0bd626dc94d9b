"""The evaluation series of paper section 4: `+experiment=table3_series1` / `table3_series2`.

Pipeline: dataset (cached) -> trained model (cached) -> evaluation. Each eligible evaluation
scene runs the 3DMTS baseline and Deep-3DMTS from the identical start. Outputs in the run
folder: trials.csv, trajectories.csv, timings.csv, start_images/, table3.csv/.md,
table3_vs_paper.md, summary.json, stages.json, settings.json, the series' figures (drawn
from those files) and videos/trial_NN.gif for evaluation.videos.
"""

from __future__ import annotations

import json
import logging
import time
from collections import Counter
from pathlib import Path

import pandas as pd

from mts.config.schema import RootConfig
from mts.core.files import write_csv, write_text
from mts.pipeline.evaluation import evaluate_trials, evaluation_config, resolve_device, training_seeds

log = logging.getLogger(__name__)


def resolve_checkpoint(cfg: RootConfig, stages: dict) -> Path:
    if cfg.evaluation.checkpoint is not None:
        log.info("stages dataset and train: skipped, evaluating checkpoint %s", cfg.evaluation.checkpoint)
        return Path(cfg.evaluation.checkpoint)
    from mts.pipeline.training import ensure_model

    model_dir, _ = ensure_model(cfg, stages)
    return model_dir / "checkpoints" / "best.ckpt"


def run_series(cfg: RootConfig, out_dir: Path) -> float:
    from mts.models.predictor import CnnPredictor

    stages: dict = {}
    checkpoint = resolve_checkpoint(cfg, stages)
    device = resolve_device(cfg.evaluation.device)
    predictor = CnnPredictor(checkpoint, device)
    forbidden = training_seeds(predictor.run_config, Path(cfg.paths.cache_dir))

    log.info("stage evaluate: %s, %d trials from seed %d, start offset %s m", cfg.evaluation.series,
             cfg.trials.n_trials, cfg.trials.seed, list(cfg.evaluation.start_offset))
    cfg = evaluation_config(cfg)
    t0 = time.perf_counter()
    skipped: Counter = Counter()
    record = evaluate_trials(cfg, predictor, checkpoint, device, forbidden, skipped, out_dir)
    stages["evaluate"] = {"seconds": time.perf_counter() - t0, "cache_hit": False}

    write_csv(pd.DataFrame(record.trials), out_dir / "trials.csv")
    write_csv(record.trajectories, out_dir / "trajectories.csv")
    write_csv(record.timings, out_dir / "timings.csv")
    settings = {"series": cfg.evaluation.series, "checkpoint": str(checkpoint.resolve()),
                "pretrained": predictor.run_config["pretrained"], "precision": predictor.run_config["precision"],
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

    figures = model_figures(checkpoint.parent.parent)  # none for a checkpoint from elsewhere
    if figures is not None:  # a sweep gathers them beside the trials' figures
        write_text(json.dumps(figures, indent=2) + "\n", out_dir / "model.json")
    log.info("stage times: %s", ", ".join(f"{k} {v['seconds']:.0f} s ({'cache hit' if v['cache_hit'] else 'ran'})"
                                          for k, v in stages.items()))
    log.info("outputs in %s", out_dir)
    return float(summary["deep_3dmts"]["final_position_delta_mm_mean"])

