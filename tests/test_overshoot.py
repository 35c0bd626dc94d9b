"""Overshoot counting and the gradient-against-size report, from hand-made run files."""

import json

import numpy as np
import pandas as pd
import pytest

from mts.analysis.overshoot import (gradient_by_size, overshooting_trials, replay_stop_rule, run_summary, steering,
                                    way_round,
                                    write_overshoot_report)

SETTINGS = {"methods": [{"name": "3dmts", "label": "3DMTS"}, {"name": "deep_3dmts", "label": "Deep-3DMTS"}],
            "reference": "3dmts"}


def _trial(trial, method, stop, start, final, end, occlusion=0.0):
    return {"trial": trial, "method": method, "steps": 30, "stop_reason": stop, "start_size": start,
            "final_size": final, "final_occlusion": occlusion,
            "final_x": end[0], "final_y": end[1], "final_z": end[2]}


def _run(tmp_path):
    trials = pd.DataFrame([
        _trial(0, "3dmts", "gradient_converged", 0.02, 0.28, (0.30, 0.60, 0.70)),
        _trial(0, "deep_3dmts", "size_reached", 0.02, 0.42, (0.33, 0.60, 0.70)),  # 30 mm on: an overshoot
        _trial(1, "3dmts", "gradient_converged", 0.02, 0.29, (0.30, 0.55, 0.70)),
        _trial(1, "deep_3dmts", "gradient_converged", 0.02, 0.30, (0.30, 0.56, 0.70)),
        _trial(2, "3dmts", "size_reached", 0.02, 0.40, (0.30, 0.55, 0.70)),  # the baseline's own
        _trial(2, "deep_3dmts", "gradient_converged", 0.02, 0.28, (0.30, 0.55, 0.70)),
    ])
    sizes = np.array([0.10, 0.26, 0.29, 0.31, 0.34, 0.40])
    steps = [{"trial": t, "method": m, "step": i, "fruit_size": s, "grad_norm": g}
             for t in (0, 1, 2) for m, scale in (("3dmts", 1.0), ("deep_3dmts", 2.0))
             for i, (s, g) in enumerate(zip(sizes, scale * np.arange(1.0, 7.0)))]
    trials.to_csv(tmp_path / "trials.csv", index=False)
    measures = [{"trial": t, "method": m, "steps_to_clear": clear, "renders_per_step": 9, "observed_steps": 6,
                 "fallback_steps": 0}
                for t, m, clear in ((0, "3dmts", 3), (0, "deep_3dmts", 2), (1, "3dmts", 5),
                                    (1, "deep_3dmts", float("nan")),  # Deep's trial 1 never cleared
                                    (2, "3dmts", 4), (2, "deep_3dmts", 6))]
    pd.DataFrame(measures).to_csv(tmp_path / "trial_measures.csv", index=False)
    pd.DataFrame(steps).to_csv(tmp_path / "trajectories.csv", index=False)
    (tmp_path / "settings.json").write_text(json.dumps(SETTINGS))
    return tmp_path, trials, pd.DataFrame(steps)


def test_an_overshoot_is_a_deep_3dmts_trial_ended_by_the_size_stop(tmp_path):
    run_dir, trials, _ = _run(tmp_path)
    assert overshooting_trials(trials, "deep_3dmts") == [0]
    summary = run_summary(run_dir)
    assert summary["overshoots"] == 1 and summary["baseline_overshoots"] == 1
    assert summary["max_final_size_pct"] == 42.0
    np.testing.assert_allclose(summary["position_delta_mm"], 40.0 / 3)  # 30 and 10 mm apart, then together
    np.testing.assert_allclose(summary["size_delta_pp"], (14.0 + 1.0 + 12.0) / 3)
    assert summary["criteria_hold"] is False  # the size criterion (<= 3 pp) fails
    assert (summary["steps_to_clear"], summary["baseline_steps_to_clear"]) == (4.0, 4.0)  # over the cleared trials


def test_the_gradient_table_takes_medians_per_size_band(tmp_path):
    _, _, steps = _run(tmp_path)
    bands = gradient_by_size(steps).set_index(["method"])
    deep = bands.loc["deep_3dmts"]
    assert deep.steps.tolist() == [3, 3, 3, 3, 3, 3]  # one step of each trial in each band
    assert deep.median_grad_norm.tolist() == [2.0, 4.0, 6.0, 8.0, 10.0, 12.0]


def test_the_report_writes_its_table_and_figure(tmp_path):
    run_dir, _, _ = _run(tmp_path)
    out = tmp_path / "report"
    table = write_overshoot_report({"a": run_dir, "b": run_dir}, out)
    assert table.overshoots.tolist() == [1, 1]
    for name in ("overshoot.csv", "overshoot.md", "grad_vs_size.png", "grad_vs_size.pdf"):
        assert (out / name).stat().st_size > 0


def test_a_probed_run_gets_its_steering_and_way_round_in_the_report(tmp_path):
    (tmp_path / "probed").mkdir(), (tmp_path / "unprobed").mkdir()
    probed, _, _ = _run(tmp_path / "probed")
    unprobed, _, _ = _run(tmp_path / "unprobed")
    # the CNN goes the array's way at half its length sideways, in both trials
    pd.DataFrame([{"trial": t, "step": i, "fruit_size": 0.05 + 0.01 * i, "stop_reason": "gradient_converged",
                   "cnn_x": 1.0, "cnn_y": -1.5, "cnn_z": 4.0, "cnn_norm": 4.4,
                   "array_x": 2.0, "array_y": -3.0, "array_z": 4.0, "array_norm": 5.4}
                  for t in (0, 1) for i in range(6)]).to_csv(probed / "array_at_deep_poses.csv", index=False)
    table = write_overshoot_report({"probed": probed, "unprobed": unprobed}, tmp_path / "report").set_index("run")
    assert table.loc["probed", "lateral_gain"] == pytest.approx(0.5)
    assert (table.loc["probed", "way_round_pairs"], table.loc["probed", "way_round_same"]) == (4, 1.0)
    assert table.loc["unprobed", ["lateral_gain", "way_round_same"]].isna().all()


def test_replaying_a_stop_rule_cuts_each_trajectory_where_the_rule_fires():
    trials = pd.DataFrame([_trial(0, "3dmts", "gradient_converged", 0.02, 0.28, (0.0, 0.0, 0.0)),
                           _trial(0, "deep_3dmts", "size_reached", 0.02, 0.41, (0.0, 0.0, 0.005))])
    norms = [9.0, 5.0, 1.2, 2.4, 1.4, 3.0, 6.0]  # running mean of 3 never below 1.5; one value is
    sizes = [0.05, 0.20, 0.27, 0.28, 0.29, 0.33, 0.41]
    steps = pd.DataFrame({"trial": 0, "method": "deep_3dmts", "step": range(7), "fruit_size": sizes,
                          "grad_norm": norms, "x": 0.0, "y": 0.0, "z": np.arange(7) / 1000})
    recorded = replay_stop_rule(trials, steps, window=3, grad_stop=1.5, method="deep_3dmts", reference="3dmts").iloc[0]
    assert (recorded.stop_step, recorded.stop_reason) == (6, "size_reached")  # what the run recorded
    single = replay_stop_rule(trials, steps, window=1, grad_stop=1.5, method="deep_3dmts", reference="3dmts").iloc[0]
    assert (single.stop_step, single.stop_reason, single.exact) == (2, "gradient_converged", True)
    np.testing.assert_allclose([single.final_size_pct, single.final_position_delta_mm], [27.0, 2.0])  # z 2 mm on
    pair = replay_stop_rule(trials, steps, window=2, grad_stop=1.5, method="deep_3dmts", reference="3dmts").iloc[0]
    assert pair.stop_reason == "size_reached"  # (1.2 + 2.4) / 2 and (2.4 + 1.4) / 2 are 1.8 and 1.9


def test_the_report_of_a_run_folder_it_cannot_read_is_one_line(tmp_path, capsys):
    from mts.analysis.overshoot import main

    run = tmp_path / "run"
    run.mkdir()
    (run / "trials.csv").write_text("trial,method\n0,3dmts\n")  # cut short: no steps, no stop reasons
    assert main([str(tmp_path / "report"), f"cut={run}"]) == 1
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines == [f"mts: {run / 'trials.csv'} is not a run's trials.csv: it lacks the column(s) steps, "
                     "final_x, final_y, final_z"], lines
    assert not (tmp_path / "report").exists()


def test_way_round_counts_the_trials_whose_cnn_takes_the_arrays_sideways_sign():
    # trial 0 goes the array's way on both axes; trial 1 the other way along x, and its y is too
    # small to set a way; the start (step 0) and late steps would flip every mean if they counted
    rows = []
    for trial, array, cnn in ((0, (3.0, -2.0), (1.0, -1.0)), (1, (-2.0, 0.5), (1.0, 0.3))):
        rows += [{"trial": trial, "step": step, "array_x": array[0], "array_y": array[1], "array_z": 1.0,
                  "cnn_x": cnn[0], "cnn_y": cnn[1]} for step in (1, 10, 19)]
        rows += [{"trial": trial, "step": step, "array_x": -9 * array[0], "array_y": -9 * array[1], "array_z": 1.0,
                  "cnn_x": 9 * cnn[0], "cnn_y": 9 * cnn[1]} for step in (0, 25)]
    rows.append({"trial": 1, "step": 5, "array_x": np.nan, "array_y": np.nan, "array_z": np.nan,
                 "cnn_x": -50.0, "cnn_y": 0.0})  # the array lost the fruit there: left out
    measured = way_round(pd.DataFrame(rows))
    assert measured["way_round_pairs"] == 3 and measured["way_round_same"] == pytest.approx(2 / 3)


def test_steering_measures_how_far_the_cnn_moves_sideways_where_the_array_would():
    # the CNN points the array's sideways way at half its length, and forward at twice the array
    array = np.array([[3.0, 4.0, 2.0], [-1.0, 0.0, 5.0], [0.0, 2.0, 1.0], [np.nan, np.nan, np.nan]])
    cnn = np.array([[1.5, 2.0, 4.0], [-0.5, 0.0, 10.0], [0.0, 1.0, 2.0], [1.0, 1.0, 1.0]])
    at_deep = pd.DataFrame({**{f"array_{a}": array[:, i] for i, a in enumerate("xyz")},
                            **{f"cnn_{a}": cnn[:, i] for i, a in enumerate("xyz")}})
    measured = steering(at_deep)
    assert measured["poses"] == 3  # the pose where the array lost the fruit is left out
    assert measured["lateral_gain"] == pytest.approx(0.5) and measured["lateral_cos"] == pytest.approx(1.0)
    assert measured["forward_gain"] == pytest.approx(2.0)
    sideways = steering(at_deep.assign(cnn_x=-at_deep.array_y, cnn_y=at_deep.array_x))  # at right angles
    assert sideways["lateral_gain"] == pytest.approx(0.0) and sideways["lateral_cos"] == pytest.approx(0.0)
