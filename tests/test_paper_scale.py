"""The paper-scale runs and the acceptance figures they must meet (slow: minutes each).

`pytest -m slow` runs them: the baseline calibration on 24 eligible scenes (about a minute and a
half), and the whole table3_series2 and table3_series1 pipeline from an empty cache with the
paper's recipe (about 20 minutes on a 2-core CPU with AMX, 2 h 20 min without bf16 units) and
with the fast recipe (about 8 and 15 minutes), and the overshoot bound on one pre-chosen block
of each series with the shipped data (the paper recipe's is as long as its pipeline; the fast
recipe's about 15 minutes without bf16 units).
"""

import json

import pandas as pd
import pytest

from conftest import compose_raw
from mts.analysis.table3 import table3_criteria
from mts.experiments.run import run
from mts.paper_numbers import UNOCCLUDED_FINAL

pytestmark = pytest.mark.slow


def test_baseline_calibration_on_24_scenes(tmp_path):
    out = tmp_path / "run"
    run(compose_raw(["+experiment=baseline_3dmts", "trials.n_trials=24", "progress=false"]), out)
    trials = pd.read_csv(out / "trials.csv")
    assert len(trials) == 24
    assert 0.012 <= trials.start_size.mean() <= 0.025
    assert 0.26 <= trials.final_size.mean() <= 0.36
    assert 25 <= trials.steps.mean() <= 50
    assert (trials.final_occlusion <= UNOCCLUDED_FINAL).sum() >= 22


def _check_table3(run_dir):
    criteria = table3_criteria(pd.read_csv(run_dir / "trials.csv"), "deep_3dmts", "3dmts")
    assert criteria.holds.all(), criteria.to_string()


def test_the_paper_pipeline_meets_the_table3_criteria(tmp_path):
    cache = tmp_path / "cache"
    s2, s1 = tmp_path / "series2", tmp_path / "series1"
    run(compose_raw(["+experiment=table3_series2", f"paths.cache_dir={cache}", "progress=false"]), s2)
    run(compose_raw(["+experiment=table3_series1", f"paths.cache_dir={cache}", "progress=false"]), s1)
    (model,) = (cache / "models").iterdir()
    metrics = json.loads((model / "metrics.json").read_text())["final"]
    assert metrics["val/median_cos"] >= 0.9 and min(metrics["val/r2_x"], metrics["val/r2_y"]) >= 0.7
    (dataset,) = (cache / "datasets").iterdir()
    meta = json.loads((dataset / "dataset.json").read_text())
    data = meta["config"]["dataset"]  # the shipped data: each trajectory's samples and the views past its end
    assert data["beyond_best_view"] and meta["n_trajectories"] == 55
    assert meta["n_samples"] == 55 * (data["samples_per_trajectory"] + len(data["beyond_best_view"]))
    assert meta["n_val"] == round(0.3 * meta["n_samples"]) and meta["n_train"] + meta["n_val"] == meta["n_samples"]
    _check_table3(s2)
    _check_table3(s1)


def test_the_fast_recipe_meets_the_table3_criteria(tmp_path):
    cache = tmp_path / "cache"
    s2, s1 = tmp_path / "series2", tmp_path / "series1"
    fast = [f"paths.cache_dir={cache}", "progress=false", "recipe=fast"]
    run(compose_raw(["+experiment=table3_series2", *fast]), s2)
    run(compose_raw(["+experiment=table3_series1", *fast]), s1)
    _check_table3(s2)
    _check_table3(s1)


# One pre-chosen 24-seed block of each series (docs/overshoot.md) and the overshoot bound: at
# most 1 Deep-3DMTS trial in 72 may end by the size stop, so a block of 24 may hold at most 1.
OVERSHOOT_BLOCKS = (("table3_series1", 3000), ("table3_series2", 4000))


def _overshoot_blocks(tmp_path, *overrides):
    from mts.analysis.overshoot import run_summary

    cache = tmp_path / "cache"
    for experiment, seed in OVERSHOOT_BLOCKS:
        out = tmp_path / experiment
        run(compose_raw([f"+experiment={experiment}", f"trials.seed={seed}", "trials.n_trials=24",
                         "evaluation.videos=[]", f"paths.cache_dir={cache}", "progress=false", *overrides]), out)
        summary = run_summary(out)
        print(experiment, summary)
        assert summary["overshoots"] <= 1, summary
        assert summary["max_final_size_pct"] <= 36.0, summary
        _check_table3(out)


@pytest.mark.parametrize("recipe", ["paper", "fast"])
def test_deep_3dmts_stops_at_the_best_view_on_fresh_blocks(tmp_path, recipe):
    _overshoot_blocks(tmp_path, f"recipe={recipe}")
