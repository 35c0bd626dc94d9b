"""Runs that share a cache: two pipelines started together, and a parallel sweep's jobs, build
each cache entry once and agree byte for byte."""

import subprocess
import sys

import pandas as pd


def _start(cache, run_dir, *extra):
    return subprocess.Popen([sys.executable, "-m", "mts.experiments", "+experiment=smoke", f"paths.cache_dir={cache}",
                             f"hydra.run.dir={run_dir}", *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def test_two_pipelines_on_one_empty_cache_build_each_entry_once(tmp_path):
    cache = tmp_path / "cache"
    procs = [_start(cache, tmp_path / f"run{i}", "evaluation.videos=[]") for i in range(2)]  # the smoke test draws them
    logs = []
    for proc in procs:
        out, err = proc.communicate(timeout=600)
        assert proc.returncode == 0, err[-3000:]
        logs.append(out + err)
    joined = "\n".join(logs)
    assert joined.count("stage dataset:") >= 2 and joined.count("trajectories, 18 samples") == 1  # built once
    assert joined.count("stage train: training model") == 1
    for name in ("trials.csv", "trajectories.csv", "table3.csv"):
        assert (tmp_path / "run0" / name).read_bytes() == (tmp_path / "run1" / name).read_bytes(), name
    assert len([p for p in (cache / "models").iterdir()]) == 1 and len(list((cache / "datasets").iterdir())) == 1


def test_a_joblib_sweep_shares_one_dataset(tmp_path):
    cache, sweep = tmp_path / "cache", tmp_path / "sweep"
    result = subprocess.run([sys.executable, "-m", "mts.experiments", "-m", "+experiment=smoke", "runner=finetune",
                             f"paths.cache_dir={cache}", f"hydra.sweep.dir={sweep}", "train.lr=1e-5,1e-4",
                             "hydra/launcher=joblib", "hydra.launcher.n_jobs=2"],
                            capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stderr[-3000:]
    logs = "\n".join(p.read_text() for p in sweep.glob("*/mts.log"))
    assert logs.count("trajectories, 18 samples") == 1 and logs.count("stage train: training model") == 2
    assert len(list((cache / "datasets").iterdir())) == 1 and len(list((cache / "models").iterdir())) == 2
    results = [pd.read_json(p, typ="series") for p in sweep.glob("*/result.json")]
    assert [r.status for r in results] == ["ok", "ok"]
