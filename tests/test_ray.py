"""Ray, on a local cluster: data generation as Ray tasks gives the local bytes for one and two
workers and when a worker is killed half-way, and a sweep on `hydra/launcher=ray` writes the
joblib launcher's rows. Needs the extra (`pip install -e '.[ray]'`, which `.ci/run` installs)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from conftest import TINY_DATA, compose_config
from fault_campaign import group_left
from test_datagen import _assert_same_dataset

pytestmark = pytest.mark.xdist_group("ray")  # one local Ray cluster at a time on this machine

pytest.importorskip("ray")

RAY = ["executor=ray", "dataset.workers=0"]


def test_data_generation_on_ray_gives_the_local_bytes_for_one_and_two_workers(tiny_dataset, tmp_path):
    from mts.pipeline.dataset import ensure_dataset

    for cpus in (1, 2):
        path, hit = ensure_dataset(compose_config([*TINY_DATA, *RAY, f"executor.num_cpus={cpus}",
                                                   f"paths.cache_dir={tmp_path / str(cpus)}"]))
        assert not hit and path.name == tiny_dataset.name
        _assert_same_dataset(tiny_dataset, path)


def _ray_workers_busy() -> list[int]:
    """Ray worker processes running a task of ours (Ray titles them after the task)."""
    out = subprocess.run(["ps", "-eo", "pid=,args="], capture_output=True, text=True).stdout
    return [int(line.split()[0]) for line in out.splitlines() if "ray::_ray_job" in line]


def test_a_killed_ray_worker_has_its_seed_run_again_and_the_bytes_hold(tiny_dataset, tmp_path):
    cache = tmp_path / "cache"
    proc = subprocess.Popen([sys.executable, "-m", "mts.experiments", "+experiment=datagen", *TINY_DATA, *RAY,
                             "executor.num_cpus=2", f"paths.cache_dir={cache}", f"hydra.run.dir={tmp_path / 'run'}"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True)
    seeds = cache / "datasets" / f".{tiny_dataset.name}.work" / "seeds"
    killed, deadline = None, time.time() + 180
    while killed is None and proc.poll() is None and time.time() < deadline:
        busy = _ray_workers_busy()
        if busy and len(list(seeds.glob("*/done.json"))) >= 1:  # half-way: a seed stored, others running
            os.kill(busy[0], signal.SIGKILL)
            killed = busy[0]
        time.sleep(0.05)
    _, err = proc.communicate(timeout=300)
    assert killed is not None, "no Ray worker was seen running a seed"
    assert proc.returncode == 0, err[-2000:]
    _assert_same_dataset(tiny_dataset, cache / "datasets" / tiny_dataset.name)
    assert _ray_processes() == [], "the local cluster outlived its run"


def _ray_processes() -> list[str]:
    """Processes of a local Ray cluster: its GCS, raylet and workers."""
    out = subprocess.run(["ps", "-eo", "stat=,args="], capture_output=True, text=True).stdout
    return [line for line in out.splitlines()
            if not line.startswith("Z") and any(name in line for name in ("gcs_server", "raylet", "ray::"))]


@pytest.mark.parametrize("to_group", [False, True], ids=["command-line", "process-group"])
def test_sigterm_stops_a_ray_run_in_one_line_and_its_cluster_with_it(tiny_dataset, tmp_path, to_group):
    cache = tmp_path / "cache"
    proc = subprocess.Popen([sys.executable, "-m", "mts.experiments", "+experiment=datagen", *TINY_DATA, *RAY,
                             "executor.num_cpus=2", f"paths.cache_dir={cache}", f"hydra.run.dir={tmp_path / 'run'}"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.time() + 180
    while not _ray_workers_busy() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before a seed was running"
    if to_group:  # to every process of the job, as SLURM stops a job step
        os.killpg(proc.pid, signal.SIGTERM)
    else:  # to the command line, as `kill PID` and Kubernetes send it
        os.kill(proc.pid, signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    lines = err.strip().splitlines()
    assert proc.returncode == 143 and "Traceback" not in err, err[-2000:]
    assert lines[-1].startswith("mts: terminated (SIGTERM)")
    assert group_left(proc.pid) == 0
    assert _ray_processes() == []  # the local cluster (in a session of its own) went with the run
    assert not (cache / "datasets" / tiny_dataset.name).exists()


SWEEP = ["+experiment=baseline_3dmts", "trials.n_trials=1", "camera.image_size=128", "controller.max_steps=25",
         "progress=false", "camera.radius=0.05,0.07"]
TIMES = ("wall_s", "seconds", "_ms", "_hz", "per_s")  # columns that time the jobs, different on every run


def _sweep(tmp_path: Path, name: str, *launcher: str) -> pd.DataFrame:
    out = tmp_path / name
    proc = subprocess.run([sys.executable, "-m", "mts.experiments", "-m", *SWEEP, f"paths.cache_dir={tmp_path}/cache",
                           f"hydra.sweep.dir={out}", *launcher], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    table = pd.read_csv(out / "sweep.csv")
    return table[[c for c in table if not any(t in c for t in TIMES)]]


def test_a_sweep_on_the_ray_launcher_writes_the_joblib_rows(tmp_path):
    joblib = _sweep(tmp_path, "joblib", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2")
    ray = _sweep(tmp_path, "ray", "hydra/launcher=ray", "hydra.launcher.num_cpus=2")
    assert list(ray["camera.radius"]) == [0.05, 0.07] and list(ray.status) == ["ok", "ok"]
    assert len(ray.columns) > 20
    pd.testing.assert_frame_equal(ray, joblib)
    assert (tmp_path / "ray" / "sweep.png").stat().st_size > 0
