"""`+experiment=bench`: servo rate, rendering and data-generation throughput, training speed and
the Table 3 pipeline's stage times, measured side by side in one run.

Writes bench.csv (section, metric, value, unit) and bench.md. Numbers are for reading, not for
asserting: the tests only check that every figure is produced and positive.
"""

from __future__ import annotations

import json
import logging
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections import Counter
from dataclasses import asdict, replace
from importlib.metadata import version
from pathlib import Path

import numpy as np
import pandas as pd

from mts.allocator import active_allocator, allocator_environment, mimalloc_library
from mts.experiments.outputs import markdown_table, write_csv, write_text
from mts.schema import RootConfig

log = logging.getLogger(__name__)


class Results:
    def __init__(self) -> None:
        self.rows: list[dict] = []

    def add(self, section: str, metric: str, value, unit: str = "") -> None:
        self.rows.append({"section": section, "metric": metric, "value": value, "unit": unit})
        log.info("bench %-9s %-44s %s %s", section, metric, f"{value:.4g}" if isinstance(value, float) else value, unit)


def machine(results: Results, precision: str) -> None:
    import torch

    cpu = "unknown"
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                   if line.startswith("model name"))
    except (OSError, StopIteration):
        cpu = platform.processor() or cpu
    results.add("machine", "cpu", cpu)
    results.add("machine", "cores", os.cpu_count())
    results.add("machine", "gpu", torch.cuda.get_device_name(0) if torch.cuda.is_available() else "none")
    results.add("machine", "torch", torch.__version__)
    results.add("machine", "pybullet", version("pybullet"))
    results.add("machine", "precision", precision)
    results.add("machine", "allocator", active_allocator())


def servo_rate(cfg: RootConfig, checkpoint: Path, results: Results, device: str) -> None:
    """Per-step stage times of both methods on the same eligible scenes."""
    from mts.experiments.episode import run_episode
    from mts.experiments.trials import compared_methods, eligible_trials, timing_rows
    from mts.models.predictor import CnnPredictor

    methods = compared_methods(cfg, CnnPredictor(checkpoint, device))
    rows = []
    for trial in eligible_trials(cfg, cfg.trials.seed, Counter(), cfg.bench.trials):
        with trial.scene as scene:
            for source, window in methods:
                result = run_episode(scene, source, scene.layout.start, cfg.controller, cfg.camera, window)
                rows += timing_rows(trial.index, result)
    timings = pd.DataFrame(rows)
    section = f"servo-{device}"
    for (method, stage), ms in timings.groupby(["method", "stage"]).ms:
        results.add(section, f"{method} {stage} median", float(ms.median()), "ms")
        results.add(section, f"{method} {stage} p95", float(ms.quantile(0.95)), "ms")
    for method, ms in timings[timings.stage == "total"].groupby("method").ms:
        results.add(section, f"{method} servo rate (median step)", 1000.0 / float(ms.median()), "Hz")


def render_limit(cfg: RootConfig, results: Results) -> float:
    """Bare renders per second, one process: the camera views of a real 3DMTS trajectory rendered
    again with nothing else done, so that data generation is compared on the same views."""
    from mts.experiments.episode import run_episode
    from mts.experiments.trials import array_source, eligible_trials
    from mts.geometry import array_poses

    source = array_source(cfg)
    (trial,) = eligible_trials(cfg, cfg.trials.seed, Counter(), 1)
    with trial.scene as scene:
        records = run_episode(scene, source, scene.layout.start, cfg.controller, cfg.camera,
                              cfg.controller.grad_window).records
        poses = [p for rec in records for p in array_poses(rec.pose, source.offsets)]
        repeats = max(1, cfg.bench.render_repeats // len(poses))
        t0 = time.perf_counter()
        for _ in range(repeats):
            for pose in poses:
                scene.render(pose)
        rate = repeats * len(poses) / (time.perf_counter() - t0)
    results.add("render", f"render limit ({cfg.camera.image_size} px, views of a 3DMTS trajectory)", rate,
                "renders/s")
    return rate


def datagen_throughput(cfg: RootConfig, limit: float, results: Results) -> None:
    """Views rendered per second by data generation (every overhead included), serial and 2 workers."""
    from mts.experiments.datagen import ensure_dataset

    serial_rate = None
    for workers in (1, 2):
        with tempfile.TemporaryDirectory(prefix="mts-bench-") as cache:
            dcfg = replace(cfg, progress=False, paths=replace(cfg.paths, cache_dir=cache),
                           dataset=replace(cfg.dataset, n_trajectories=cfg.bench.datagen_trajectories,
                                           workers=workers))
            t0 = time.perf_counter()
            path, _ = ensure_dataset(dcfg)
            wall = time.perf_counter() - t0
            meta = json.loads((path / "dataset.json").read_text())
        rate = meta["rendered_views"] / wall
        results.add("datagen", f"{workers} worker(s): views rendered per second", rate, "views/s")
        results.add("datagen", f"{workers} worker(s): ratio to the render limit", rate / limit, "x")
        results.add("datagen", f"{workers} worker(s): samples per second", meta["n_samples"] / wall, "samples/s")
        if workers == 1:
            serial_rate = rate
        else:
            results.add("datagen", "2 workers over serial", rate / serial_rate, "x")


def bare_training_rate(data, cfg: RootConfig, precision: str, n_batches: int, warmup_batches: int = 0) -> float:
    """Images per second of a bare PyTorch training loop: the model, data, batch and precision
    of the Lightning loop, nothing around them. The first `warmup_batches` are run, not timed."""
    import lightning as L
    import torch

    from mts.models.network import GradientRegressor

    L.seed_everything(0, verbose=False)
    net = GradientRegressor(cfg.model.n_outputs).to(memory_format=torch.channels_last)
    optimiser = torch.optim.SGD(net.parameters(), lr=cfg.train.lr, momentum=cfg.train.momentum)
    images, t0 = 0, time.perf_counter()
    for index, (x, y) in enumerate(data.train_dataloader()):
        if index == warmup_batches:
            images, t0 = 0, time.perf_counter()
        if index == warmup_batches + n_batches:
            break
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=precision.startswith("bf16")):
            loss = ((net(x).float() - y) ** 2).sum()
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
        images += len(y)
    return images / (time.perf_counter() - t0)


def training_speed(cfg: RootConfig, dataset_dir: Path, precision: str, results: Results) -> None:
    """Training images per second: our Lightning loop against a bare PyTorch loop, same everything;
    and the bare loop under glibc's malloc against mimalloc, each in a fresh process. Every loop
    runs one untimed warm-up batch first (where the data has a batch to spare)."""
    import lightning as L
    import torch

    from mts.experiments.finetune import TrainTimer, skip_nan_fill_of_new_tensors
    from mts.models.data import GradientDataModule
    from mts.models.module import GradientRegressionModule
    from mts.models.network import GradientRegressor

    data = GradientDataModule(dataset_dir, cfg.train.batch_size, cfg.model.input_size)
    data.setup()
    available = len(data.train_dataloader())
    n_batches = min(cfg.bench.train_batches, available)
    warmup = 1 if available > n_batches else 0
    bare = bare_training_rate(data, cfg, precision, n_batches, warmup)

    L.seed_everything(0, verbose=False)
    module = GradientRegressionModule(GradientRegressor(cfg.model.n_outputs).to(memory_format=torch.channels_last),
                                      cfg.train.lr, cfg.train.momentum, cfg.train.lr_decay_epoch,
                                      cfg.train.lr_decay_factor)
    timer = TrainTimer(warmup)
    trainer = L.Trainer(max_epochs=1, precision=precision, limit_train_batches=warmup + n_batches,
                        limit_val_batches=0, logger=False, enable_checkpointing=False, enable_progress_bar=False,
                        enable_model_summary=False, deterministic=True, callbacks=[timer])
    skip_nan_fill_of_new_tensors()
    trainer.fit(module, datamodule=data)
    ours = timer.images / timer.seconds
    results.add("train", "bare PyTorch loop", bare, "images/s")
    results.add("train", "Lightning loop", ours, "images/s")
    results.add("train", "Lightning over bare", ours / bare, "x")

    rates = {name: _bare_rate_in_process(dataset_dir, cfg, precision, n_batches, warmup, name)
             for name in ("system", "mimalloc") if name == "system" or mimalloc_library() is not None}
    for name, rate in rates.items():
        results.add("train", f"bare loop, {name} allocator (fresh process)", rate, "images/s")
    if len(rates) == 2:
        results.add("train", "mimalloc over system allocator", rates["mimalloc"] / rates["system"], "x")


def _bare_rate_in_process(dataset_dir: Path, cfg: RootConfig, precision: str, n_batches: int,
                          warmup_batches: int, allocator: str) -> float:
    """`bare_training_rate` in a new Python process started with the given allocator, after the
    warm-up batches (the first batch touches every buffer once under any allocator)."""
    env = allocator_environment(allocator, dict(os.environ))
    job = {"dataset_dir": str(dataset_dir), "cfg": asdict(cfg), "precision": precision, "n_batches": n_batches,
           "warmup_batches": warmup_batches}
    with tempfile.TemporaryDirectory(prefix="mts-bench-") as tmp:
        job_file = Path(tmp) / "job.json"
        job_file.write_text(json.dumps(job))
        done = subprocess.run([sys.executable, "-m", "mts.experiments.bench", str(job_file)], env=env,
                              capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"bench: bare training loop under {allocator} failed: {done.stderr.strip()[-500:]}")
    return float(done.stdout.strip().splitlines()[-1])


def pipeline_stages(cfg: RootConfig, results: Results) -> None:
    """Stage times of a table3_series2 run from an empty cache (bench.series_run, else run it)."""
    if cfg.bench.series_run is not None:
        stages = json.loads((Path(cfg.bench.series_run) / "stages.json").read_text())
    else:
        from mts.experiments.series import run_series

        with tempfile.TemporaryDirectory(prefix="mts-bench-") as tmp:
            scfg = replace(cfg, progress=False, paths=replace(cfg.paths, cache_dir=f"{tmp}/cache"))
            run_series(scfg, Path(tmp))
            stages = json.loads((Path(tmp) / "stages.json").read_text())
    for stage, info in stages.items():
        results.add("pipeline", f"{stage}{' (cache hit)' if info['cache_hit'] else ''}", info["seconds"], "s")
    results.add("pipeline", "total", sum(info["seconds"] for info in stages.values()), "s")


def run_bench(cfg: RootConfig, out_dir: Path) -> float:
    from mts.experiments.finetune import ensure_model, resolve_dataset, resolve_precision
    from mts.experiments.series import resolve_device

    results = Results()
    precision = resolve_precision(cfg.train.precision)
    machine(results, precision)
    model_dir, _ = ensure_model(cfg)
    dataset_dir, _ = resolve_dataset(cfg)  # cached by now
    checkpoint = model_dir / "checkpoints" / "best.ckpt"
    servo_rate(cfg, checkpoint, results, "cpu")
    if resolve_device("auto") == "cuda":
        gpu_cfg = replace(cfg, renderer=replace(cfg.renderer, backend="egl"))
        servo_rate(gpu_cfg, checkpoint, results, "cuda")
    limit = render_limit(cfg, results)
    datagen_throughput(cfg, limit, results)
    training_speed(cfg, dataset_dir, precision, results)
    pipeline_stages(cfg, results)

    frame = pd.DataFrame(results.rows)
    write_csv(frame, out_dir / "bench.csv")
    sections = []
    for section, rows in frame.groupby("section", sort=False):
        sections.append(f"## {section}\n\n" + markdown_table(rows[["metric", "value", "unit"]]))
    write_text("# mts benchmark\n\n" + "\n".join(sections), out_dir / "bench.md")
    deep = frame[frame.metric == "deep_3dmts servo rate (median step)"]
    return float(deep.value.iloc[0]) if len(deep) else float("nan")


if __name__ == "__main__":  # one bare training-loop measurement, for _bare_rate_in_process
    from mts.models.data import GradientDataModule
    from mts.schema import validate_config

    spec = json.loads(Path(sys.argv[1]).read_text())
    job_cfg = validate_config(spec["cfg"])
    job_data = GradientDataModule(Path(spec["dataset_dir"]), job_cfg.train.batch_size, job_cfg.model.input_size)
    job_data.setup()
    print(bare_training_rate(job_data, job_cfg, spec["precision"], spec["n_batches"], spec["warmup_batches"]))
