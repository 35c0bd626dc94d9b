"""`+experiment=datagen`: generate (or reuse from the cache) the paper's training data."""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path

from mts.config.schema import RootConfig
from mts.core.files import copy_file, write_text
from mts.experiments.runner import Runner
from mts.pipeline.dataset import ensure_dataset

log = logging.getLogger(__name__)


class DatagenRunner(Runner):
    makes_data = True

    def run(self, cfg: RootConfig, out_dir: Path) -> float:
        return run_datagen(cfg, out_dir)


def run_datagen(cfg: RootConfig, out_dir: Path) -> float:
    t0 = time.perf_counter()
    path, hit = ensure_dataset(cfg)
    wall = time.perf_counter() - t0
    meta = json.loads((path / "dataset.json").read_text())
    copy_file(path / "dataset_preview.png", out_dir / "dataset_preview.png")
    summary = {"dataset": str(path.resolve()), "cache_hit": hit, "wall_s": wall,
               "samples_per_s": meta["n_samples"] / wall, **{k: meta[k] for k in (
                   "fingerprint", "n_trajectories", "n_samples", "n_train", "n_val", "skipped")}}
    write_text(json.dumps(summary, indent=2) + "\n", out_dir / "datagen.json")
    log.info("dataset %s (%s): %d trajectories, %d samples (%d train / %d val), skipped %s; "
             "wall %.1f s, %.1f samples/s", path.resolve(), "cache hit" if hit else "built", meta["n_trajectories"],
             meta["n_samples"], meta["n_train"], meta["n_val"], meta["skipped"], wall, summary["samples_per_s"])
    return float(meta["n_samples"])
