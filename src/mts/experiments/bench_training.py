"""The bench's training figures: our Lightning loop against a bare PyTorch loop; and for each
recipe the bare loop under mimalloc against glibc's malloc, side by side in fresh processes, and
the share of the machine's fp32 matrix-product peak, read beside each batch, that the training's
own allocator reaches."""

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


class MatmulProbe:
    """The fp32 matrix-product rate on this process's threads, measured on buffers made once, so
    that a probe between training batches allocates nothing: each reading is the best of
    `passes` products of `size`x`size` matrices."""

    def __init__(self, size: int = 2048, passes: int = 2):
        import torch

        self.a, self.b = torch.randn(size, size), torch.randn(size, size)
        self.out = torch.empty(size, size)
        self.flop, self.passes = 2 * size ** 3, passes
        torch.mm(self.a, self.b, out=self.out)

    def gflops(self) -> float:
        import torch

        best = float("inf")
        for _ in range(self.passes):
            t0 = time.perf_counter()
            torch.mm(self.a, self.b, out=self.out)
            best = min(best, time.perf_counter() - t0)
        return self.flop / best / 1e9


def bare_training_rate(data, cfg: RootConfig, precision: str, n_batches: int, warmup_batches: int = 0,
                       probe: MatmulProbe | None = None) -> dict:
    """A bare PyTorch training loop: the model, data, batch and precision of the Lightning loop,
    nothing around them. The first `warmup_batches` are run, not timed. Returns the images per
    second of the timed batches ("rate") and, with a `probe`, the matrix-product rate read before
    and after every timed batch ("peaks", GFLOPS), so that each batch can be set against the
    peak beside it: this host's speed moves by tens of percent within minutes."""
    import lightning as L
    import torch

    from mts.models.network import GradientRegressor

    L.seed_everything(0, verbose=False)
    net = GradientRegressor(cfg.model.n_outputs).to(memory_format=torch.channels_last)
    optimiser = torch.optim.SGD(net.parameters(), lr=cfg.train.lr, momentum=cfg.train.momentum)
    sizes, seconds, peaks = [], [], []
    for index, (x, y) in enumerate(data.train_dataloader()):
        if index == warmup_batches + n_batches:
            break
        timed = index >= warmup_batches
        if timed and probe is not None and not peaks:
            peaks.append(probe.gflops())
        t0 = time.perf_counter()
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=precision.startswith("bf16")):
            loss = ((net(x).float() - y) ** 2).sum()
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
        if timed:
            seconds.append(time.perf_counter() - t0)
            sizes.append(len(y))
            if probe is not None:
                peaks.append(probe.gflops())
    return {"rate": sum(sizes) / sum(seconds), "sizes": sizes, "seconds": seconds, "peaks": peaks}


def share_of_peak(timed: dict, gflop_per_image: float) -> float:
    """The median over the timed batches of each batch's GFLOPS over the mean of the two peak
    readings around it, in percent."""
    import statistics

    shares = [size * gflop_per_image / seconds / ((before + after) / 2)
              for size, seconds, before, after in zip(timed["sizes"], timed["seconds"], timed["peaks"],
                                                      timed["peaks"][1:])]
    return 100 * statistics.median(shares)


SHARE_OF_PEAK = "training step's share of the matrix-product peak (the training's allocator)"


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
    """The recipe's bare loop under glibc's malloc and under mimalloc, each in a fresh process, each
    batch set against the matrix-product peak read beside it: the share of the peak that each
    allocator reaches, their ratio (which the host's changing speed cancels out of), and the
    share that the allocator the training uses reaches (fp32: the peak is fp32's)."""
    import statistics

    from mts.models.data import read_samples
    from mts.pipeline.training_run import cpu_threads, training_allocator

    # The batches its data has, counted from samples.csv: the images are loaded by the timed processes.
    samples = read_samples(dataset_dir / "samples.csv", ("split",))
    available = math.ceil(int((samples.split == "train").sum()) / cfg.train.batch_size)
    n_batches = min(cfg.bench.train_batches, available)
    warmup = 1 if available > n_batches else 0
    work = training_gflop_per_image(cfg)
    timed = {name: _bare_rate_in_process(dataset_dir, cfg, precision, n_batches, warmup, name)
             for name in ("system", "mimalloc") if name == "system" or mimalloc_library() is not None}
    shares = {name: share_of_peak(run, work) for name, run in timed.items()}
    for name, run in timed.items():
        results.add("train", f"bare loop, {name} allocator (fresh process)", run["rate"], "images/s", recipe)
        results.add("train", f"bare loop, {name} allocator: share of the peak beside it", shares[name], "%", recipe)
    if len(timed) == 2:
        results.add("train", "mimalloc over system allocator", shares["mimalloc"] / shares["system"], "x", recipe)
    used = training_allocator(cpu_threads(cfg))  # mimalloc only where installed, so timed above
    results.add("train", "fp32 matrix-product peak", statistics.median(timed[used]["peaks"]), "GFLOPS", recipe)
    results.add("train", "training work per image (forward and backward)", work, "GFLOP", recipe)
    results.add("train", SHARE_OF_PEAK, shares[used], "%", recipe)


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
    bare = bare_training_rate(data, cfg, precision, n_batches, warmup)["rate"]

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
                          warmup_batches: int, allocator: str) -> dict:
    """`bare_training_rate` with a peak probe, in a new Python process started with the given
    allocator, after the warm-up batches (the first batch touches every buffer once under any
    allocator)."""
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
    return json.loads(done.stdout.strip().splitlines()[-1])


if __name__ == "__main__":  # one bare training-loop measurement, for _bare_rate_in_process
    from mts.config.schema import read_config
    from mts.models.data import GradientDataModule
    from mts.pipeline.training_run import skip_nan_fill_of_new_tensors

    spec = json.loads(Path(sys.argv[1]).read_text())
    job_cfg = read_config(spec["cfg"])
    job_data = GradientDataModule(Path(spec["dataset_dir"]), job_cfg.train.batch_size, job_cfg.model.input_size)
    job_data.setup()
    skip_nan_fill_of_new_tensors()
    print(json.dumps(bare_training_rate(job_data, job_cfg, spec["precision"], spec["n_batches"],
                                        spec["warmup_batches"], MatmulProbe())))
