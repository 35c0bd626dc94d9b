"""`+experiment=finetune`: fine-tune the ResNet18 gradient regressor (or reuse the cached model)."""

from __future__ import annotations

import json
import logging
from pathlib import Path

from mts.config.schema import RootConfig
from mts.core.files import copy_file, write_text
from mts.experiments.runner import Runner
from mts.pipeline.training import MODEL_FILES, ensure_model, model_figures

log = logging.getLogger(__name__)


class FinetuneRunner(Runner):
    makes_data = True

    def run(self, cfg: RootConfig, out_dir: Path) -> float:
        return run_finetune(cfg, out_dir)


def run_finetune(cfg: RootConfig, out_dir: Path) -> float:
    model_dir, hit = ensure_model(cfg)
    for name in MODEL_FILES:
        copy_file(model_dir / name, out_dir / name)
    metrics = json.loads((model_dir / "metrics.json").read_text())
    final = metrics["final"]
    write_text(json.dumps(model_figures(model_dir), indent=2) + "\n", out_dir / "summary.json")
    log.info("model %s (%s); %s, %s; final train/mse %.3f val/mse %.3f, R2 x %.2f y %.2f z %.2f, "
             "median cos %.3f; best val/mse %.3f at epoch %d; %.1f train images/s, training wall %.0f s",
             model_dir.resolve(), "cache hit" if hit else "trained", metrics["precision"],
             "ImageNet-pretrained" if metrics["pretrained"] else "random init", final["train/mse"],
             final["val/mse"], final.get("val/r2_x", float("nan")), final.get("val/r2_y", float("nan")),
             final.get("val/r2_z", float("nan")), final["val/median_cos"], metrics["best"]["val/mse"],
             metrics["best"]["epoch"], metrics["train_images_per_s"] or 0.0, metrics["wall_s"])
    return float(metrics["best"]["val/mse"])
