"""The bench's training figures: our Lightning loop against a bare PyTorch loop; and for each
recipe the bare loop under mimalloc against glibc's malloc, side by side in fresh processes, and
the share of the machine's fp32 matrix-product peak that the training's own allocator reaches."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict
from pathlib import Path

from mts.config.schema import RootConfig
from mts.core.allocator import allocator_environment, mimalloc_library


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


SHARE_OF_PEAK = "training step's share of the matrix-product peak (the training's allocator)"


def matmul_peak_gflops(threads: int, size: int = 2048, passes: int = 3) -> float:
    """The fp32 matrix-product rate on `threads` threads, the best of `passes` passes of about
    2e10 FLOP each: the roof a training step's convolutions and products can reach on this CPU."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        a, b = torch.randn(size, size), torch.randn(size, size)
        torch.mm(a, b)
        repeats, best = max(1, round(2e10 / (2 * size ** 3))), 0.0
        for _ in range(passes):
            t0 = time.perf_counter()
            for _ in range(repeats):
                torch.mm(a, b)
            best = max(best, 2 * size ** 3 * repeats / (time.perf_counter() - t0) / 1e9)
        return best
    finally:
        torch.set_num_threads(before)


def training_gflop_per_image(cfg: RootConfig) -> float:
    """The forward and backward floating-point work of one training image at the recipe's input
    size (torch's FLOP counter: convolutions and products, which are nearly all of it)."""
    import torch
    from torch.utils.flop_counter import FlopCounterMode

    from mts.models.network import GradientRegressor

    net = GradientRegressor(cfg.model.n_outputs)
    x = torch.randn(2, 3, cfg.model.input_size, cfg.model.input_size)
    with FlopCounterMode(display=False) as counter:
        net(x).sum().backward()
    return counter.get_total_flops() / 2 / 1e9


def allocator_rates(cfg: RootConfig, dataset_dir: Path, precision: str, results, recipe: str) -> None:
    """The recipe's bare loop under glibc's malloc and under mimalloc, each in a fresh process, and
    the share of the matrix-product peak that the allocator the training uses reaches (fp32:
    the peak is fp32's)."""
    from mts.models.data import read_samples
    from mts.pipeline.training_run import cpu_threads, training_allocator

    # The batches its data has, counted from samples.csv: the images are loaded by the timed processes.
    samples = read_samples(dataset_dir / "samples.csv", ("split",))
    available = math.ceil(int((samples.split == "train").sum()) / cfg.train.batch_size)
    n_batches = min(cfg.bench.train_batches, available)
    warmup = 1 if available > n_batches else 0
    rates = {name: _bare_rate_in_process(dataset_dir, cfg, precision, n_batches, warmup, name)
             for name in ("system", "mimalloc") if name == "system" or mimalloc_library() is not None}
    for name, rate in rates.items():
        results.add("train", f"bare loop, {name} allocator (fresh process)", rate, "images/s", recipe)
    if len(rates) == 2:
        results.add("train", "mimalloc over system allocator", rates["mimalloc"] / rates["system"], "x", recipe)
    used = training_allocator(precision) if training_allocator(precision) in rates else "system"
    peak = matmul_peak_gflops(cpu_threads(cfg) or os.cpu_count() or 1)
    work = training_gflop_per_image(cfg)
    results.add("train", "fp32 matrix-product peak", peak, "GFLOPS", recipe)
    results.add("train", "training work per image (forward and backward)", work, "GFLOP", recipe)
    results.add("train", SHARE_OF_PEAK, 100 * rates[used] * work / peak, "%", recipe)


def training_speed(cfg: RootConfig, dataset_dir: Path, precision: str, results) -> None:
    """Training images per second: our Lightning loop against a bare loop, same everything. Every
    loop runs one untimed warm-up batch first (where the data has a batch to spare)."""
    import lightning as L
    import torch

    from mts.models.callbacks import TrainTimer
    from mts.models.data import GradientDataModule
    from mts.models.module import GradientRegressionModule
    from mts.models.network import GradientRegressor
    from mts.pipeline.training_run import skip_nan_fill_of_new_tensors

    data = GradientDataModule(dataset_dir, cfg.train.batch_size, cfg.model.input_size)
    data.setup()
    available = len(data.train_dataloader())
    n_batches = min(cfg.bench.train_batches, available)
    warmup = 1 if available > n_batches else 0
    skip_nan_fill_of_new_tensors()
    bare = bare_training_rate(data, cfg, precision, n_batches, warmup)

    L.seed_everything(0, verbose=False)
    net = GradientRegressor(cfg.model.n_outputs).to(memory_format=torch.channels_last)
    module = GradientRegressionModule(net, cfg.train.lr, cfg.train.momentum, cfg.train.lr_decay_epoch,
                                      cfg.train.lr_decay_factor)
    timer = TrainTimer(warmup)
    trainer = L.Trainer(max_epochs=1, precision=precision, limit_train_batches=warmup + n_batches,
                        limit_val_batches=0, logger=False, enable_checkpointing=False, enable_progress_bar=False,
                        enable_model_summary=False, deterministic=True, callbacks=[timer])
    trainer.fit(module, datamodule=data)
    ours = timer.images / timer.seconds
    results.add("train", "bare PyTorch loop", bare, "images/s")
    results.add("train", "Lightning loop", ours, "images/s")
    results.add("train", "Lightning over bare", ours / bare, "x")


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
        done = subprocess.run([sys.executable, "-m", "mts.experiments.bench_training", str(job_file)], env=env,
                              capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"bench: bare training loop under {allocator} failed: {done.stderr.strip()[-500:]}")
    return float(done.stdout.strip().splitlines()[-1])


if __name__ == "__main__":  # one bare training-loop measurement, for _bare_rate_in_process
    from mts.config.schema import read_config
    from mts.models.data import GradientDataModule
    from mts.pipeline.training_run import skip_nan_fill_of_new_tensors

    spec = json.loads(Path(sys.argv[1]).read_text())
    job_cfg = read_config(spec["cfg"])
    job_data = GradientDataModule(Path(spec["dataset_dir"]), job_cfg.train.batch_size, job_cfg.model.input_size)
    job_data.setup()
    skip_nan_fill_of_new_tensors()
    print(bare_training_rate(job_data, job_cfg, spec["precision"], spec["n_batches"], spec["warmup_batches"]))
