"""The 3DMTS baseline end to end on the real simulator, at a small image size."""

import filecmp

import pandas as pd
import pytest

from conftest import TINY, compose_raw
from mts.experiments.run import run

OVERRIDES = ["+experiment=baseline_3dmts", "trials.n_trials=2", *TINY]


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    """The same config run twice, from two different working directories."""
    outs = []
    for name in ("a", "b"):
        cwd = tmp_path_factory.mktemp(f"cwd_{name}")
        with pytest.MonkeyPatch.context() as mp:
            mp.chdir(cwd)
            out = cwd / "run"
            run(compose_raw(OVERRIDES), out)
        outs.append(out)
    return outs


def test_outputs_follow_the_contract(two_runs):
    out = two_runs[0]
    for name in ("trials.csv", "trajectories.csv", "timings.csv", "baseline_trajectories.png",
                 "baseline_trajectories.pdf"):
        assert (out / name).stat().st_size > 0, name
    trials = pd.read_csv(out / "trials.csv")
    assert {"trial", "scene_seed", "method", "steps", "stop_reason", "start_size", "final_size",
            "start_occlusion", "final_occlusion", "final_x", "final_y", "final_z"} <= set(trials.columns)
    traj = pd.read_csv(out / "trajectories.csv")
    assert {"trial", "method", "step", "x", "y", "z", "fruit_size", "grad_x", "grad_y", "grad_z",
            "grad_norm"} <= set(traj.columns)
    assert len(trials) == 2 and (trials.method == "3dmts").all()
    assert len(traj) == (trials.steps + 1).sum()  # every step recorded, the final pose included


def test_camera_gets_round_the_leaf_and_the_fruit_grows(two_runs):
    trials = pd.read_csv(two_runs[0] / "trials.csv")
    traj = pd.read_csv(two_runs[0] / "trajectories.csv")
    assert ((trials.start_occlusion > 0.02) & (trials.start_occlusion < 0.85)).all()  # eligible
    assert (trials.final_occlusion <= 0.05).all()
    assert (trials.final_size > 8 * trials.start_size).all()
    assert (trials.stop_reason != "step_cap").all()
    for _, path in traj.groupby("trial"):
        assert path.x.iloc[-1] - path.x.iloc[0] > 0.15  # moved in towards the fruit
        assert abs(path.y.iloc[-1] - path.y.iloc[0]) + abs(path.z.iloc[-1] - path.z.iloc[0]) > 0.02


def test_same_seed_gives_identical_csvs_from_any_working_directory(two_runs):
    a, b = two_runs
    for name in ("trials.csv", "trajectories.csv"):
        assert filecmp.cmp(a / name, b / name, shallow=False), name
