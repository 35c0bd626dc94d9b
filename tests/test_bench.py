"""The benchmark in miniature: every figure is produced and positive (timings are not asserted)."""

import importlib.util

import pandas as pd
import pytest
from omegaconf import OmegaConf

from conftest import compose_raw
from mts.core.allocator import mimalloc_library
from mts.experiments.bench_training import SHARE_OF_PEAK
from mts.config.schema import validate_config
from mts.experiments.run import run


# The default run times the paper's two methods, one recipe, the run's scene and the local pool;
# the whole of bench_smoke (both recipes, the hybrid and deep_3dmts_full with their own trainings,
# the greenhouse beside the run's scene, data generation on Ray beside the local pool) takes
# several times as long and runs with -m slow.
NARROWED = ["bench.recipes=[fast]", "bench.methods=[3dmts,deep_3dmts]", "bench.scenes=[]", "bench.executors=[]"]


@pytest.mark.parametrize("narrowed", [
    pytest.param(NARROWED, id="paper_methods_one_recipe"),
    # bench_smoke's data generation on a local Ray cluster: one cluster at a time, with test_ray.py
    pytest.param([], id="bench_smoke", marks=[pytest.mark.slow, pytest.mark.xdist_group("ray")])])
def test_bench_produces_every_figure(tmp_path, narrowed):
    out = tmp_path / "run"
    overrides = ["+experiment=bench_smoke", f"paths.cache_dir={tmp_path}/cache", *narrowed]
    run(compose_raw(overrides), out, overrides)
    asked = validate_config(compose_raw(overrides)).bench
    recipes = list(asked.recipes)
    bench = pd.read_csv(out / "bench.csv")
    assert list(dict.fromkeys(bench.recipe)) == ["all", *recipes]
    for recipe in recipes:  # each recipe has its own pipeline and servo figures
        own = set(bench[bench.recipe == recipe].metric)
        assert {"deep_3dmts servo rate (median step)", "dataset", "train", "evaluate", "total"} <= own, recipe
    assert not (tmp_path / "cache").exists()  # the pipelines ran in empty caches of their own
    for recipe in recipes:  # each pipeline is a series run with its own record
        record = OmegaConf.load(out / "pipelines" / recipe / ".hydra" / "config.yaml")
        assert (record.runner._target_.endswith("SeriesRunner") and
                (out / "pipelines" / recipe / "trials.csv").stat().st_size > 0)
    numbers = bench[bench.section != "machine"]
    values = pd.to_numeric(numbers.value)
    assert (values > 0).all(), numbers[values <= 0]
    metrics = set(numbers.metric)
    for expected in ("3dmts render median", "3dmts segment median", "3dmts gradient median", "3dmts update median",
                     "deep_3dmts render median", "deep_3dmts preprocess median", "deep_3dmts forward median",
                     "deep_3dmts segment median", "deep_3dmts update median",
                     "deep_3dmts servo rate (median step)", "3dmts servo rate (median step)",
                     "2 workers over serial", "1 worker(s): ratio to the render limit", "Lightning over bare",
                     "bare loop, system allocator (fresh process)", "dataset", "train", "evaluate", "total",
                     *(f"scene {name}: render time over the run's scene" for name in asked.scenes)):
        assert expected in metrics, expected
    for recipe in recipes:  # each recipe's training, under each allocator and against the machine's peak
        own = set(bench[bench.recipe == recipe].metric)
        assert {"bare loop, system allocator (fresh process)", "fp32 matrix-product peak", SHARE_OF_PEAK,
                "bare loop, system allocator: share of the peak beside it"} <= own
        if mimalloc_library() is not None:
            assert "mimalloc over system allocator" in own
    if bench[bench.metric == "precision"].value.iloc[0].startswith("bf16"):  # pre-casting is for bf16 models
        assert "pre-cast over autocast per call" in metrics
    machine = set(bench[bench.section == "machine"].metric)
    assert {"cpu", "cores (available)", "torch", "pybullet", "precision", "allocator"} <= machine
    if "ray" in asked.executors and importlib.util.find_spec("ray") is not None:  # the extra, beside the local pool
        assert {"executor ray, 2 workers: views rendered per second",
                "executor ray, 2 workers over the local pool's"} <= metrics
    sections = {line for line in (out / "bench.md").read_text().splitlines() if line.startswith("## ")}
    assert {"## servo-cpu", *(f"## servo-cpu-{name}" for name in asked.scenes),
            *(f"## servo-cpu-robot-{name}" for name in asked.robots)} <= sections  # the arm beside the floating camera
    summary = (out / "bench_summary.md").read_text()
    assert "Deep-3DMTS servo rate" in summary and "table3_series2 from an empty cache: total" in summary
    assert f"| {' | '.join(f'{r} recipe' for r in recipes)} |" in summary


def test_each_batch_is_set_against_the_peak_read_beside_it():
    from mts.experiments.bench_training import share_of_peak

    # 64 images of 1 GFLOP in 1 s against peaks of 100 then 60 then 140 GFLOPS: the host slowed
    # during the second batch and recovered; each batch is judged by the two readings around it
    timed = {"sizes": [64, 64], "seconds": [1.0, 1.0], "peaks": [100.0, 60.0, 140.0]}
    assert share_of_peak(timed, 1.0) == pytest.approx(100 * (64 / 80 + 64 / 100) / 2)
    steady = {"sizes": [64] * 3, "seconds": [1.0, 2.0, 1.0], "peaks": [128.0] * 4}
    assert share_of_peak(steady, 1.0) == pytest.approx(50.0)  # the median batch, not the slow one


def test_each_recipe_is_the_command_line_with_its_recipe(tmp_path):
    from mts.experiments.bench_configs import recipe_overrides

    overrides = ["+experiment=bench", "recipe=fast", "trials.n_trials=2", "renderer=egl"]
    configs = {name: validate_config(compose_raw(recipe_overrides(name, overrides, tmp_path / name)))
               for name in ("paper", "fast")}
    fast = validate_config(compose_raw(["recipe=fast"]))
    assert [c.model.input_size for c in configs.values()] == [224, fast.model.input_size]
    assert all(c.trials.n_trials == 2 and c.renderer.backend.endswith("EglRenderer") and
               c.runner["_target_"].endswith("SeriesRunner") and not c.progress
               for c in configs.values())  # the user's other overrides reach every recipe, run as a series
    assert configs["fast"].paths.cache_dir == str(tmp_path / "fast")
