"""The bench's data-generation rows: views per second of the local pool, serial and at 2 workers,
and of each of bench.executors at 2 workers beside it (every overhead included)."""

from __future__ import annotations

import json
import logging
import tempfile
import time
from dataclasses import replace

from mts.config.schema import RootConfig
from mts.core.errors import UserError

log = logging.getLogger(__name__)


def datagen_throughput(cfg: RootConfig, limit: float, results, executors: dict[str, RootConfig]) -> None:
    """Views rendered per second by data generation (every overhead included): the local pool
    serial and at 2 workers, then each of bench.executors at 2 workers beside it."""
    from mts.pipeline.dataset import ensure_dataset

    def rate_of(run_cfg: RootConfig, workers: int) -> tuple[float, dict]:
        with tempfile.TemporaryDirectory(prefix="mts-bench-") as cache:
            dcfg = replace(run_cfg, progress=False, paths=replace(run_cfg.paths, cache_dir=cache),
                           dataset=replace(run_cfg.dataset, n_trajectories=cfg.bench.datagen_trajectories,
                                           workers=workers))
            t0 = time.perf_counter()
            path, _ = ensure_dataset(dcfg)
            wall = time.perf_counter() - t0
            meta = json.loads((path / "dataset.json").read_text())
        return meta["rendered_views"] / wall, {"samples_per_s": meta["n_samples"] / wall}

    local = {}
    for workers in (1, 2):
        rate, extra = rate_of(cfg, workers)
        local[workers] = rate
        results.add("datagen", f"{workers} worker(s): views rendered per second", rate, "views/s")
        results.add("datagen", f"{workers} worker(s): ratio to the render limit", rate / limit, "x")
        results.add("datagen", f"{workers} worker(s): samples per second", extra["samples_per_s"], "samples/s")
    results.add("datagen", "2 workers over serial", local[2] / local[1], "x")
    for name, ecfg in executors.items():
        try:
            rate, _ = rate_of(replace(cfg, executor=ecfg.executor), 2)
        except UserError as err:  # the executor's extra is not installed: say so, measure the rest
            log.warning("bench: executor %s not timed: %s", name, err)
            continue
        results.add("datagen", f"executor {name}, 2 workers: views rendered per second", rate, "views/s")
        results.add("datagen", f"executor {name}, 2 workers over the local pool's", rate / local[2], "x")


def executor_configs(cfg: RootConfig, overrides: list[str]) -> dict[str, RootConfig]:
    """Each of bench.executors' configs: this command line with `executor=` set to it."""
    from mts.config.schema import validate_config
    from mts.experiments.compose import compose_config

    return {name: validate_config(compose_config(overrides, "executor", name)) for name in cfg.bench.executors}
