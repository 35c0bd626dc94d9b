"""The soak: its report from a hand-made soak.csv, a short soak end to end, and (slow) the full
1000-episode soak against its targets."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from mts.analysis.soak_report import soak_summary
from mts.experiments.run import run
from conftest import compose_raw


@pytest.fixture(scope="module")
def smoke_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("smoke_cache")


def hand_made(episodes: int = 20) -> pd.DataFrame:
    e = np.arange(episodes)
    return pd.DataFrame({
        "episode": e, "scene_seed": 100 + e,
        "rss_mb": np.where(e < 5, 100.0 + 10 * e, 200.0 + e - 5),  # grows in the warm-up, then 1 MiB each
        "open_fds": np.where(e == 12, 9, 8), "pybullet_clients": 0,
        "3dmts_step_ms": np.where(e < 10, 10.0, 10.5),  # +5 % in the second half
        "deep_3dmts_step_ms": 5.0,
    })


def test_the_report_measures_growth_after_the_warmup_and_drift_between_windows():
    summary = soak_summary(hand_made(), warmup=6, window=5, methods=["3dmts", "deep_3dmts"])
    assert summary["rss_mb"]["after_warmup"] == 200.0  # episode 5, the warm-up's last
    assert summary["memory_growth_pct"] == pytest.approx(7.0)  # 214 MiB at the end
    assert summary["open_fds"] == {"after_first": 8, "after_warmup": 8, "max_after_warmup": 9, "last": 8}
    assert summary["step_time_drift_pct"]["3dmts"] == pytest.approx(5.0)
    assert summary["step_time_drift_pct"]["deep_3dmts"] == 0.0
    met = summary["targets_met"]
    assert not met["memory_growth_le_5pct"] and not met["open_fds_flat"]
    assert met["pybullet_clients_flat"] and met["3dmts_step_time_drift_le_10pct"]
    assert met["deep_3dmts_step_time_drift_le_10pct"]


def test_a_short_soak_records_every_episode_and_closes_every_client(tmp_path, smoke_cache):
    out = tmp_path / "soak"
    run(compose_raw(["+experiment=soak", f"paths.cache_dir={smoke_cache}", "progress=false",
                     "soak.episodes=3", "soak.warmup=1", "soak.window=1"]), out)
    soak = pd.read_csv(out / "soak.csv")
    assert list(soak.episode) == [0, 1, 2] and soak.scene_seed.is_monotonic_increasing
    assert (soak.pybullet_clients == 0).all()  # each scene's worlds are gone once it is closed
    assert (soak.open_fds > 0).all() and (soak.rss_mb > 50).all()
    assert (soak["3dmts_steps"] > 0).all() and (soak["3dmts_step_ms"] > 0).all()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["episodes"] == 3 and set(summary["targets_met"]) == {
        "memory_growth_le_5pct", "open_fds_flat", "pybullet_clients_flat", "3dmts_step_time_drift_le_10pct",
        "deep_3dmts_step_time_drift_le_10pct"}
    assert (out / "soak.png").stat().st_size > 0 and (out / "soak.pdf").stat().st_size > 0


@pytest.mark.slow
def test_the_full_soak_holds_memory_descriptors_and_clients(tmp_path, smoke_cache):
    out = tmp_path / "soak"
    run(compose_raw(["+experiment=soak", f"paths.cache_dir={smoke_cache}", "progress=false"]), out)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["episodes"] == 1000
    met = summary["targets_met"]
    assert met["memory_growth_le_5pct"] and met["open_fds_flat"] and met["pybullet_clients_flat"], summary
    # Step-time drift is a timing on a shared machine: reported (soak.md), not asserted.
    print(f"step-time drift: {summary['step_time_drift_pct']}")


def test_a_greenhouse_soak_leaves_no_files_outside_its_run_folder_and_the_cache(tmp_path, monkeypatch):
    import tempfile

    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setenv("TMPDIR", str(scratch))  # worker processes, too
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    out = tmp_path / "soak"
    run(compose_raw(["+experiment=soak", f"paths.cache_dir={tmp_path / 'cache'}", "progress=false",
                     "scene=greenhouse", "segmentation=hsv_red_tracked", "soak.episodes=2", "soak.warmup=1",
                     "soak.window=1"]), out)
    assert len(pd.read_csv(out / "soak.csv")) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cache", "soak", "tmp"]
    assert [p for p in scratch.rglob("*") if not p.is_dir()] == []  # importing torch makes an empty folder
    assert not [p for p in scratch.iterdir() if p.name.startswith("mts")]
