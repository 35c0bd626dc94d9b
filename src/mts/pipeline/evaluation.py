"""The evaluation stage (paper section 4): the run's methods on each eligible evaluation scene.

Trials run in this process or in spawned worker processes; a trial's scene follows from its
seed alone and its images from the scene and the poses alone, so any number of workers records
the same bytes.
"""

from __future__ import annotations

import logging
from collections import Counter
from pathlib import Path

import cv2
from tqdm import tqdm

from mts.core.run_record import read_resolved
from mts.config.schema import RootConfig, read_config
from mts.config.setting import Setting, evaluation_setting
from mts.control.episode import Method
from mts.core.errors import UserError
from mts.core.files import write_bytes
from mts.pipeline.components import built
from mts.pipeline.dataset_meta import read_dataset_meta
from mts.pipeline.methods import RunMethods
from mts.pipeline.records import TrialRecord, run_trial
from mts.sim.scenarios import Trial, TrialSpec, eligible_specs, eligible_trials

log = logging.getLogger(__name__)


def checkpoint_run_configs(checkpoints: dict[str, Path]) -> dict[str, dict]:
    """Each learned method's training-time run config, every distinct checkpoint read once."""
    from mts.models.checkpoint import load_regressor

    by_path = {path: load_regressor(path)[1] for path in dict.fromkeys(checkpoints.values())}
    return {name: by_path[path] for name, path in checkpoints.items()}


def forbidden_seeds(run_configs: dict[str, dict], cache_dir: Path) -> set[int]:
    """Scene seeds that any learned method of the run was trained on (from their run configs)."""
    return set().union(*(training_seeds(run_config, cache_dir) for run_config in run_configs.values()))


def training_seeds(run_config: dict, cache_dir: Path) -> set[int]:
    """Scene seeds of the data the model was trained on (from the checkpoint, else its dataset)."""
    if "dataset_scene_seeds" in run_config:
        return set(run_config["dataset_scene_seeds"])
    meta = cache_dir / "datasets" / run_config["dataset_fingerprint"] / "dataset.json"
    if not meta.exists():
        raise UserError("cannot check evaluation seeds against the training data: the checkpoint "
                        f"names no scene seeds and its dataset {meta.parent} is not in the cache")
    return set(read_dataset_meta(meta.parent)["scene_seeds"])


def resolve_device(choice: str) -> str:
    import torch

    if choice == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    return choice


def evaluate_trial(cfg: RootConfig, setting: Setting, methods: list[Method], trial: Trial,
                   out_dir: Path) -> TrialRecord:
    """Every method from the trial's start; writes the start image and closes the trial's scene."""
    with trial.scene as scene:
        ok, png = cv2.imencode(".png", cv2.cvtColor(scene.render(scene.layout.start), cv2.COLOR_RGB2BGR))
        (out_dir / "start_images").mkdir(exist_ok=True)
        write_bytes(png.tobytes(), out_dir / "start_images" / f"trial_{trial.index:02d}.png")
        return run_trial(cfg, setting, trial, methods)


_worker: tuple[RootConfig, Setting, list[Method]] | None = None  # a trial worker's, set up once


def _start_trial_worker(run_dir: Path, device: str, threads: int | None) -> None:
    """A worker's config and methods, from the run folder alone: the record as the run resolved
    it (.hydra/resolved.yaml) and what the run wrote beside it before any trial (RunMethods.write)."""
    import torch

    global _worker
    # A share of the cores each for the worker's torch work (None: the executor's own); the CNN
    # forward itself always runs on mts.models.predictor.INFERENCE_THREADS, so any number of
    # workers records the same bytes.
    if threads is not None:
        torch.set_num_threads(threads)
    cfg = built(read_config(read_resolved(run_dir)))  # the run validated it
    setting = evaluation_setting(cfg)
    _worker = cfg, setting, RunMethods.read(run_dir).build(cfg, setting, device)


def _trial_job(spec: TrialSpec, out_dir: Path) -> TrialRecord:
    cfg, setting, methods = _worker
    return evaluate_trial(cfg, setting, methods, spec.build(setting), out_dir)


def evaluate_trials(cfg: RootConfig, setting: Setting, built: list[Method], device: str,
                    forbidden: set[int], skipped: Counter, out_dir: Path) -> TrialRecord:
    """Every eligible trial of `setting` (the evaluation's), its rows in trial order, run here
    (with `built`, the methods built in this process for it) or by the executor's workers (each
    building its own setting and methods from the run folder `out_dir`: its record and methods,
    written before; a job carries the folder and a trial's seed, nothing else)."""
    n_trials = cfg.trials.n_trials
    bar = tqdm(total=n_trials, desc=f"{cfg.evaluation.series} trials", unit="trial", disable=not cfg.progress,
               dynamic_ncols=True)
    record = TrialRecord()
    try:
        if device == "cuda":  # one process on a GPU, which processes (or Ray tasks, asking for none) would share
            return _evaluate_here(cfg, setting, built, forbidden, skipped, out_dir, record, bar)
        requested = cfg.evaluation.workers
        threads = cfg.executor.threads_per_worker(requested, n_trials)
        with cfg.executor.pool(requested, n_trials, _start_trial_worker, (out_dir, device, threads)) as pool:
            if pool.inline:
                return _evaluate_here(cfg, setting, built, forbidden, skipped, out_dir, record, bar)
            futures, pending = [], set()
            for spec in eligible_specs(cfg, setting, cfg.trials.seed, skipped, n_trials, forbidden):
                if len(pending) >= pool.workers:  # at most pool.workers trials in flight
                    finished, pending = pool.wait_any(pending)
                    bar.update(len(finished))
                futures.append(pool.submit(_trial_job, spec, out_dir))
                pending.add(futures[-1])
            while pending:
                finished, pending = pool.wait_any(pending)
                bar.update(len(finished))
            for future in futures:  # in trial order, whichever worker ran it
                record.extend(future.result())
        return record
    finally:
        bar.close()


def _evaluate_here(cfg: RootConfig, setting: Setting, built: list[Method], forbidden: set[int], skipped: Counter,
                   out_dir: Path, record: TrialRecord, bar: tqdm) -> TrialRecord:
    for trial in eligible_trials(cfg, setting, cfg.trials.seed, skipped, cfg.trials.n_trials, forbidden):
        record.extend(evaluate_trial(cfg, setting, built, trial, out_dir))
        bar.update(1)
    return record
