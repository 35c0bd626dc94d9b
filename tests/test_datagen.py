"""Dataset generation: sampling rule, splits, cache reuse, determinism, resume, parallelism."""

import filecmp
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from command_line import run_command_line
from conftest import TINY_DATA as TINY_DATASET
from conftest import compose_config
from mts.pipeline.dataset import dataset_fingerprint, ensure_dataset

TINY_DATA = [*TINY_DATASET, "+experiment=datagen"]


def _config(cache: Path, *extra: str):
    return compose_config([*TINY_DATA, f"paths.cache_dir={cache}", *extra])


def _assert_same_dataset(a: Path, b: Path) -> None:
    for name in ("samples.csv", "trajectories.csv", "dataset.json"):
        assert filecmp.cmp(a / name, b / name, shallow=False), name
    images = sorted(p.relative_to(a) for p in a.glob("*/*.png"))
    assert images == sorted(p.relative_to(b) for p in b.glob("*/*.png"))
    _, mismatch, errors = filecmp.cmpfiles(a, b, [str(p) for p in images], shallow=False)
    assert not mismatch and not errors


@pytest.fixture(scope="module")
def reference(tiny_dataset):
    return tiny_dataset


def test_layout_counts_and_sampling_rule(reference):
    samples = pd.read_csv(reference / "samples.csv")
    meta = json.loads((reference / "dataset.json").read_text())
    assert len(samples) == 18 and meta["n_samples"] == 18 and meta["n_trajectories"] == 3
    assert (meta["n_train"], meta["n_val"]) == (13, 5)  # round(0.3 * 18) = 5 validation samples
    assert {"sample_id", "trajectory_id", "scene_seed", "step", "split", "image", "grad_x", "grad_y", "grad_z",
            "drot_x", "drot_y", "fruit_size", "x", "y", "z", "qx", "qy", "qz", "qw"} <= set(samples.columns)
    steps = pd.read_csv(reference / "trajectories.csv")
    for trajectory_id, rows in samples.groupby("trajectory_id"):
        n = len(steps[steps.trajectory_id == trajectory_id])
        picked = rows.step.tolist()
        assert picked[0] == 0 and picked[-2:] == [n - 2, n - 1]  # the first step and the last two
        assert all(1 <= s <= 14 for s in picked[1:3])  # early: 1-based steps 2-15
        assert 15 <= picked[3] < n - 2  # middle
    for image in samples.image:
        assert (reference / image).stat().st_size > 0
    assert meta["scene_seeds"] == sorted(meta["scene_seeds"]) and min(meta["scene_seeds"]) >= 100000
    assert (reference / "dataset_preview.png").stat().st_size > 0
    assert not (reference / "seeds").exists() and not list(reference.parent.glob(".*"))  # no work, partial or lock


def test_same_config_gives_the_same_bytes_and_the_cache_is_reused(reference, tmp_path):
    cfg = _config(tmp_path)
    path, hit = ensure_dataset(cfg)
    _assert_same_dataset(reference, path)
    again, hit = ensure_dataset(cfg)
    assert hit and again == path
    assert path.name == dataset_fingerprint(cfg)
    # values that change the content change the fingerprint; workers and progress do not
    assert dataset_fingerprint(_config(tmp_path, "dataset.val_fraction=0.4")) != path.name
    assert dataset_fingerprint(_config(tmp_path, "dataset.workers=2", "progress=true")) == path.name
    assert dataset_fingerprint(_config(tmp_path, "dataset.workers=0")) == path.name


def test_two_workers_give_the_serial_bytes(reference, tmp_path):
    """Even at the fewest candidate seeds the serial run needed: the last seed's result is
    counted before running short is decided, however many seeds are still running."""
    meta = json.loads((reference / "dataset.json").read_text())
    needed = max(meta["scene_seeds"]) - _config(tmp_path).dataset.seed + 1
    path, _ = ensure_dataset(_config(tmp_path, "dataset.workers=2", "trials.n_trials=1",
                                     f"trials.max_candidates={needed}"))
    _assert_same_dataset(reference, path)


@pytest.mark.parametrize("extra", [[], ["scene=greenhouse", "segmentation=hsv_red_tracked"],
                                   ["dataset=randomized", "executor=ray"]], ids=["table1", "greenhouse", "mixture-ray"])
def test_a_data_worker_builds_the_drivers_config_from_the_work_folder_alone(tmp_path, extra, monkeypatch):
    """What a seed's task carries is the work folder and the seed: the worker's config, read from
    the folder's record, is the driver's, value for value."""
    from mts.pipeline import dataset_simulation as simulation

    monkeypatch.setattr(simulation, "_worker", None)  # this process's, put back after the test
    cfg = _config(tmp_path, *extra)
    simulation.write_data_record(cfg, tmp_path)
    simulation._start_data_worker(tmp_path)
    assert simulation._worker == cfg


def _datagen_cli(cache: Path) -> subprocess.Popen:
    overrides = [*TINY_DATA, f"paths.cache_dir={cache}", f"hydra.run.dir={cache}/run_{time.time_ns()}"]
    return subprocess.Popen([sys.executable, "-m", "mts.experiments", *overrides],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def test_killed_run_resumes_to_the_same_bytes(reference, tmp_path):
    proc = _datagen_cli(tmp_path)
    seeds = tmp_path / "datasets" / f".{reference.name}.work" / "seeds"
    deadline = time.time() + 120
    while len(list(seeds.glob("*/done.json"))) < 3 and proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, "the run finished before it could be interrupted"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (tmp_path / "datasets" / reference.name).exists()  # nothing looks complete
    finished = len(list(seeds.glob("*/done.json")))
    path, hit = ensure_dataset(_config(tmp_path))
    assert not hit and finished >= 3
    _assert_same_dataset(reference, path)


def test_concurrent_runs_on_one_fingerprint_do_not_corrupt_each_other(reference, tmp_path):
    procs = [_datagen_cli(tmp_path) for _ in range(2)]
    for proc in procs:
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err.decode()[-2000:]
    _assert_same_dataset(reference, tmp_path / "datasets" / reference.name)


def test_split_by_trajectory_keeps_trajectories_whole(tmp_path):
    path, _ = ensure_dataset(_config(tmp_path, "dataset.split_by=trajectory"))
    samples = pd.read_csv(path / "samples.csv")
    assert (samples.groupby("trajectory_id").split.nunique() == 1).all()
    assert set(samples.split) == {"train", "val"}


@pytest.mark.parametrize("override, key", [
    ("dataset.n_trajectories=0", "dataset.n_trajectories"),
    ("dataset.n_trajectories=-4", "dataset.n_trajectories"),
    ("dataset.val_fraction=1.0", "dataset.val_fraction"),
    ("dataset.val_fraction=0", "dataset.val_fraction"),
    ("dataset.n_early=20", "dataset.n_early"),  # more than the 14 steps of the early window
    ("dataset.n_last=9", "dataset.samples_per_trajectory"),  # windows add up to more than 6
    ("dataset.workers=-1", "dataset.workers"),
    ("dataset.val_fraction=0.01", "dataset.val_fraction=0.01 is invalid: leaves a split empty: 0 of 18 samples"),
    ("dataset.val_fraction=0.99", "dataset.val_fraction=0.99 is invalid: leaves a split empty: 18 of 18 samples"),
    ("dataset.split_by=trajectory dataset.n_trajectories=1", "leaves a split empty: 1 of 1 trajectories"),
])
def test_bad_dataset_values_fail_before_simulating(tmp_path, override, key):
    result = run_command_line(tmp_path, [*TINY_DATA, *override.split(), f"paths.cache_dir={tmp_path}/cache"])
    assert result.returncode == 2
    message = result.stderr.strip()
    assert "\n" not in message and key in message, message
    assert list(tmp_path.iterdir()) == []


def test_unwritable_cache_folder_fails_before_simulating(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    result = run_command_line(tmp_path, [*TINY_DATA, f"paths.cache_dir={blocker}/cache"])
    assert result.returncode == 2 and "paths.cache_dir" in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_every_pipeline_experiment_shares_the_training_data():
    """Series 2 moves the evaluation starts only; the dataset (and so the model) is the same, and
    datagen and finetune prepare it with `dataset=beyond_best_view`; alone they keep the paper's."""
    keys = {dataset_fingerprint(compose_config([f"+experiment={name}"]))
            for name in ("table3_series1", "table3_series2", "paper")}
    keys |= {dataset_fingerprint(compose_config([f"+experiment={name}", "dataset=beyond_best_view"]))
             for name in ("datagen", "finetune")}
    assert len(keys) == 1
    paper = {dataset_fingerprint(compose_config(overrides)) for overrides in
             (["+experiment=datagen"], ["+experiment=finetune"], ["+experiment=table3_series2", "dataset=paper"])}
    assert len(paper) == 1 and not paper & keys


def test_views_beyond_the_best_view_are_bigger_and_their_gradient_points_back(reference, tmp_path):
    """dataset.beyond_best_view adds views past each trajectory's end along the optical axis,
    labelled with the array's gradient there: the fruit is bigger than at the best view, and the
    gradient's forward component is negative (the array says go back). The paper data keeps its key."""
    assert dataset_fingerprint(_config(tmp_path, "dataset.beyond_best_view=[]")) == reference.name
    path, _ = ensure_dataset(_config(tmp_path, "dataset.beyond_best_view=[0.02,0.04]"))
    assert path.name != reference.name
    samples = pd.read_csv(path / "samples.csv")
    plain, beyond = samples[~samples.beyond], samples[samples.beyond]
    paper = pd.read_csv(reference / "samples.csv")
    for column in ("grad_x", "grad_y", "grad_z", "fruit_size", "x", "step"):
        assert plain[column].tolist() == paper[column].tolist()  # the trajectories' own samples unchanged
    assert len(beyond) == 6 and (beyond.grad_z < 0).all()
    steps = pd.read_csv(path / "trajectories.csv")
    assert len(steps) == len(pd.read_csv(reference / "trajectories.csv"))  # not steps of the servo
    for trajectory_id, rows in beyond.groupby("trajectory_id"):
        best = steps[steps.trajectory_id == trajectory_id].iloc[-1]
        assert (rows.fruit_size.diff().dropna() > 0).all() and rows.fruit_size.min() > best.fruit_size
        assert rows.step.tolist() == [best.step + 1, best.step + 2]
    meta = json.loads((path / "dataset.json").read_text())
    assert meta["n_samples"] == 24 and meta["config"]["dataset"]["beyond_best_view"] == [0.02, 0.04]
