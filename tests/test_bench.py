"""The benchmark in miniature: every figure is produced and positive (timings are not asserted)."""

import pandas as pd

from conftest import compose_raw
from mts.core.allocator import mimalloc_library
from mts.experiments.run import run


def test_bench_produces_every_figure(tmp_path):
    out = tmp_path / "run"
    run(compose_raw(["+experiment=bench_smoke", f"paths.cache_dir={tmp_path}/cache"]), out)
    bench = pd.read_csv(out / "bench.csv")
    numbers = bench[bench.section != "machine"]
    values = pd.to_numeric(numbers.value)
    assert (values > 0).all(), numbers[values <= 0]
    metrics = set(numbers.metric)
    for expected in ("3dmts render median", "3dmts segment median", "3dmts gradient median", "3dmts update median",
                     "deep_3dmts render median", "deep_3dmts preprocess median", "deep_3dmts forward median",
                     "deep_3dmts segment median", "deep_3dmts update median",
                     "deep_3dmts servo rate (median step)", "3dmts servo rate (median step)",
                     "2 workers over serial", "1 worker(s): ratio to the render limit", "Lightning over bare",
                     "bare loop, system allocator (fresh process)", "dataset", "train", "evaluate", "total"):
        assert expected in metrics, expected
    if mimalloc_library() is not None:
        assert "mimalloc over system allocator" in metrics
    machine = set(bench[bench.section == "machine"].metric)
    assert {"cpu", "cores (available)", "torch", "pybullet", "precision", "allocator"} <= machine
    assert "## servo-cpu" in (out / "bench.md").read_text()
    summary = (out / "bench_summary.md").read_text()
    assert "Deep-3DMTS servo rate" in summary and "table3_series2 from an empty cache: total" in summary
