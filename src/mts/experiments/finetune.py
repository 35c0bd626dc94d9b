"""Fine-tuning the ResNet18 gradient regressor (paper section 3.2): `+experiment=finetune`.

The trained model is cached under `${paths.cache_dir}/models/<key>/`, the key covering the
dataset fingerprint and every value that changes the weights. Training runs in the entry's
partial folder; an interrupted training resumes from its `checkpoints/last.ckpt`.
Model folder: csv/metrics.csv (Lightning), checkpoints/{best,last}.ckpt, metrics.json,
fig3_loss.png/.pdf.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import time
from dataclasses import asdict
from pathlib import Path

import pandas as pd
from lightning.fabric.plugins.io.torch_io import TorchCheckpointIO
from lightning.pytorch.callbacks import Callback

from mts.allocator import active_allocator
from mts.experiments.cache import CacheEntry, fingerprint
from mts.experiments.outputs import write_csv, write_text
from mts.schema import RootConfig

log = logging.getLogger(__name__)

MODEL_FILES = ("metrics.json", "fig3_loss.png", "fig3_loss.pdf", "csv/metrics.csv",
               "checkpoints/best.ckpt", "checkpoints/last.ckpt")


def has_fast_bf16() -> bool:
    """bf16 autocast pays off on GPUs with bf16 and on CPUs with AMX or AVX-512 bf16 units."""
    import torch

    if torch.cuda.is_available():
        return torch.cuda.is_bf16_supported()
    try:
        flags = Path("/proc/cpuinfo").read_text()
    except OSError:
        return False
    return " amx_bf16" in flags or " avx512_bf16" in flags


def resolve_precision(choice: str) -> str:
    if choice != "auto":
        return choice
    return "bf16-mixed" if has_fast_bf16() else "32-true"


def model_key(cfg: RootConfig, dataset_key: str, weights: Path | None, precision: str) -> str:
    train = {k: v for k, v in asdict(cfg.train).items() if k != "dataset_dir"}
    return fingerprint({"dataset": dataset_key, "model": {**asdict(cfg.model), "weights_path": None},
                        "weights": weights.name if weights else None, "train": train, "precision": precision})


def resolve_dataset(cfg: RootConfig) -> tuple[Path, bool]:
    """The dataset to train on: the configured folder, or the generated/cached one."""
    if cfg.train.dataset_dir is not None:
        return Path(cfg.train.dataset_dir), True
    from mts.experiments.datagen import ensure_dataset

    return ensure_dataset(cfg)


def ensure_model(cfg: RootConfig, stages: dict | None = None) -> tuple[Path, bool]:
    """The trained model folder for this config, trained if needed. Returns (path, cache hit).

    `stages`, if given, receives each stage's wall time and whether it hit the cache.
    """
    from mts.models.weights import find_weights

    stages = {} if stages is None else stages
    log.info("stage dataset: looking for %s", "the configured folder" if cfg.train.dataset_dir else "a cached dataset")
    t0 = time.perf_counter()
    dataset_dir, dataset_hit = resolve_dataset(cfg)
    stages["dataset"] = {"seconds": time.perf_counter() - t0, "cache_hit": dataset_hit}
    log.info("stage dataset: %s (%s)", dataset_dir.resolve(), "cache hit" if dataset_hit else "built")
    dataset_key = json.loads((dataset_dir / "dataset.json").read_text())["fingerprint"]
    weights = find_weights(cfg.model.pretrained, cfg.model.weights_path)
    precision = resolve_precision(cfg.train.precision)
    entry = CacheEntry(Path(cfg.paths.cache_dir), "models", model_key(cfg, dataset_key, weights, precision))
    t0 = time.perf_counter()
    hit = entry.is_complete()
    if not hit:
        with entry.locked():
            hit = entry.is_complete()
            if not hit:
                log.info("stage train: training model %s (%s, %s)", entry.key, precision,
                         "ImageNet weights" if weights else "random init")
                train_model(cfg, dataset_dir, dataset_key, weights, precision, entry.start())
                entry.publish()
    stages["train"] = {"seconds": time.perf_counter() - t0, "cache_hit": hit}
    log.info("stage train: model %s (%s)", entry.final.resolve(), "cache hit" if hit else "trained")
    return entry.final, hit


def train_model(cfg: RootConfig, dataset_dir: Path, dataset_key: str, weights: Path | None,
                precision: str, work: Path) -> dict:
    """Train in `work` (resuming from work/checkpoints/last.ckpt); write metrics.json and Fig. 3."""
    import lightning as L
    import torch
    from lightning.pytorch.loggers import CSVLogger

    from mts.models.data import GradientDataModule
    from mts.models.module import GradientRegressionModule
    from mts.models.network import GradientRegressor

    for name in ("lightning", "lightning.pytorch", "lightning.fabric"):  # print once, via Hydra's handlers
        logging.getLogger(name).handlers.clear()
        logging.getLogger(name).propagate = True
    L.seed_everything(cfg.train.seed, workers=True, verbose=False)
    net = GradientRegressor(cfg.model.n_outputs)
    if weights is not None:
        net.load_imagenet(torch.load(weights, map_location="cpu", weights_only=True))
    net = net.to(memory_format=torch.channels_last)
    scene_seeds = json.loads((dataset_dir / "dataset.json").read_text()).get("scene_seeds", [])
    run_config = {"model": asdict(cfg.model), "train": asdict(cfg.train), "dataset_fingerprint": dataset_key,
                  "dataset_scene_seeds": scene_seeds,
                  "precision": precision, "pretrained": weights is not None,
                  "weights_file": weights.name if weights else None}
    module = GradientRegressionModule(net, cfg.train.lr, cfg.train.momentum, cfg.train.lr_decay_epoch,
                                      cfg.train.lr_decay_factor, run_config=run_config)
    data = GradientDataModule(dataset_dir, cfg.train.batch_size, cfg.model.input_size, cfg.train.jitter_px,
                              cfg.train.seed, cfg.model.n_outputs)
    last = work / "checkpoints" / "last.ckpt"
    earlier_metrics = _set_aside_metrics(work) if last.exists() else None
    timer = TrainTimer()
    trainer = L.Trainer(
        max_epochs=cfg.train.epochs, accelerator="auto", devices=1, precision=precision,
        logger=CSVLogger(save_dir=work, name="csv", version=""),
        callbacks=[*checkpoint_callbacks(work / "checkpoints"), timer], plugins=[DirectCheckpointIO()],
        deterministic=True, enable_progress_bar=cfg.progress, enable_model_summary=False,
        num_sanity_val_steps=0, log_every_n_steps=1,
        limit_train_batches=cfg.train.limit_train_batches, limit_val_batches=cfg.train.limit_val_batches)
    skip_nan_fill_of_new_tensors()
    if last.exists():
        log.info("resuming training from %s", last)
    t0 = time.perf_counter()
    trainer.fit(module, datamodule=data, ckpt_path=str(last) if last.exists() else None)
    wall = time.perf_counter() - t0
    if earlier_metrics is not None:
        _merge_metrics(work, earlier_metrics)
    metrics = summarise(work, run_config, wall, timer)
    write_text(json.dumps(metrics, indent=2) + "\n", work / "metrics.json")
    from mts.analysis.loss_figure import draw_loss_figure

    draw_loss_figure(work)
    return metrics


def skip_nan_fill_of_new_tensors() -> None:
    """Keep `deterministic=True`'s deterministic kernels, without its NaN-filling of every new
    tensor (`torch.utils.deterministic.fill_uninitialized_memory`, a debugging aid for kernels
    that read memory they never wrote). The fill cost 156 ms of a 64-image training step here
    (12 %) and slows every later forward pass in the process; no kernel reads those values, so
    the results are the same bit for bit."""
    import torch

    torch.utils.deterministic.fill_uninitialized_memory = False


def checkpoint_callbacks(folder: Path) -> list:
    """best.ckpt when val/mse improves, and last.ckpt after every epoch (what a resume needs).

    Lightning's own `save_last=True` writes last.ckpt only when best.ckpt is written, which
    leaves it behind the final epoch whenever validation did not improve. best.ckpt holds the
    weights and hyperparameters only: it is for inference, and a resume reads last.ckpt.
    """
    from lightning.pytorch.callbacks import ModelCheckpoint

    return [ModelCheckpoint(dirpath=folder, filename="best", monitor="val/mse", mode="min",
                            save_weights_only=True, enable_version_counter=False),
            ModelCheckpoint(dirpath=folder, filename="last", enable_version_counter=False)]


class DirectCheckpointIO(TorchCheckpointIO):
    """Lightning's checkpoint writer, saving straight into a temporary file that then replaces
    the checkpoint. Lightning pickles into memory first and copies that to the file: about
    twice the time for last.ckpt (90 MB, written every epoch)."""

    def save_checkpoint(self, checkpoint: dict, path, storage_options=None) -> None:
        import torch

        if storage_options is not None:
            return super().save_checkpoint(checkpoint, path, storage_options)
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_name(path.name + ".partial")
        torch.save(checkpoint, partial)
        os.replace(partial, path)


class TrainTimer(Callback):
    """Counts training images and the time of the training batches' part of each epoch
    (after `warmup_batches` untimed batches, for benchmarks).

    Lightning runs the validation loop before `on_train_epoch_end`, so the clock stops when
    validation starts (or at the epoch's end when there is none).
    """

    def __init__(self, warmup_batches: int = 0) -> None:
        self.images, self.seconds, self._t0 = 0, 0.0, None
        self.warmup_batches, self._batches = warmup_batches, 0

    def on_train_epoch_start(self, trainer, pl_module) -> None:
        self._t0 = time.perf_counter()

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx) -> None:
        self._batches += 1
        if self._batches <= self.warmup_batches:  # run, not timed: the clock restarts after it
            self._t0 = time.perf_counter()
            return
        self.images += len(batch[1])

    def _stop(self) -> None:
        if self._t0 is not None:
            self.seconds += time.perf_counter() - self._t0
            self._t0 = None

    def on_validation_epoch_start(self, trainer, pl_module) -> None:
        self._stop()

    def on_train_epoch_end(self, trainer, pl_module) -> None:
        self._stop()


def _set_aside_metrics(work: Path) -> pd.DataFrame | None:
    """Lightning's CSVLogger deletes an existing metrics.csv; keep its rows for the merge."""
    path = work / "csv" / "metrics.csv"
    if not path.exists():
        return None
    frame = pd.read_csv(path)
    path.unlink()
    return frame


def _merge_metrics(work: Path, earlier: pd.DataFrame) -> None:
    path = work / "csv" / "metrics.csv"
    later = pd.read_csv(path)
    first_resumed = later.epoch.min()
    merged = pd.concat([earlier[earlier.epoch < first_resumed], later], ignore_index=True)
    write_csv(merged, path)


def epoch_table(metrics_csv: Path) -> pd.DataFrame:
    """One row per epoch with train/mse and the val/* metrics (Lightning logs them on two rows)."""
    raw = pd.read_csv(metrics_csv)
    return raw.groupby("epoch").agg("last").reset_index()


def summarise(work: Path, run_config: dict, wall: float, timer) -> dict:
    table = epoch_table(work / "csv" / "metrics.csv")
    final = table.iloc[-1]
    best = table.loc[table["val/mse"].idxmin()]
    val_keys = [c for c in table.columns if c.startswith("val/")]
    return {
        "final": {"epoch": int(final.epoch) + 1, "train/mse": float(final["train/mse"]),
                  **{k: float(final[k]) for k in val_keys}},
        "best": {"epoch": int(best.epoch) + 1, **{k: float(best[k]) for k in val_keys}},
        "epochs": int(len(table)),
        "train_images_per_s": timer.images / timer.seconds if timer.seconds else None,
        "wall_s": wall, "allocator": active_allocator(),
        "precision": run_config["precision"], "pretrained": run_config["pretrained"],
        "weights_file": run_config["weights_file"], "dataset_fingerprint": run_config["dataset_fingerprint"],
    }


def link_or_copy(source: Path, target: Path) -> None:
    """Hard-link a cached file into a run folder (copy across file systems)."""
    target.parent.mkdir(parents=True, exist_ok=True)
    if target.exists():
        target.unlink()
    try:
        os.link(source, target)
    except OSError:
        shutil.copyfile(source, target)


def run_finetune(cfg: RootConfig, out_dir: Path) -> float:
    model_dir, hit = ensure_model(cfg)
    for name in MODEL_FILES:
        link_or_copy(model_dir / name, out_dir / name)
    metrics = json.loads((model_dir / "metrics.json").read_text())
    final = metrics["final"]
    log.info("model %s (%s); %s, %s; final train/mse %.3f val/mse %.3f, R2 x %.2f y %.2f z %.2f, "
             "median cos %.3f; best val/mse %.3f at epoch %d; %.1f train images/s, training wall %.0f s",
             model_dir.resolve(), "cache hit" if hit else "trained", metrics["precision"],
             "ImageNet-pretrained" if metrics["pretrained"] else "random init", final["train/mse"],
             final["val/mse"], final.get("val/r2_x", float("nan")), final.get("val/r2_y", float("nan")),
             final.get("val/r2_z", float("nan")), final["val/median_cos"], metrics["best"]["val/mse"],
             metrics["best"]["epoch"], metrics["train_images_per_s"] or 0.0, metrics["wall_s"])
    return float(metrics["best"]["val/mse"])
