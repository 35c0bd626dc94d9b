"""Overshoot counting and the gradient-against-size report, from hand-made run files."""

import numpy as np
import pandas as pd

from mts.analysis.overshoot import gradient_by_size, overshooting_trials, run_summary, write_overshoot_report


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
    pd.DataFrame(steps).to_csv(tmp_path / "trajectories.csv", index=False)
    return tmp_path, trials, pd.DataFrame(steps)


def test_an_overshoot_is_a_deep_3dmts_trial_ended_by_the_size_stop(tmp_path):
    run_dir, trials, _ = _run(tmp_path)
    assert overshooting_trials(trials) == [0]
    summary = run_summary(run_dir)
    assert summary["overshoots"] == 1 and summary["baseline_overshoots"] == 1
    assert summary["max_final_size_pct"] == 42.0
    np.testing.assert_allclose(summary["position_delta_mm"], 40.0 / 3)  # 30 and 10 mm apart, then together
    np.testing.assert_allclose(summary["size_delta_pp"], (14.0 + 1.0 + 12.0) / 3)
    assert summary["criteria_hold"] is False  # the size criterion (<= 3 pp) fails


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
