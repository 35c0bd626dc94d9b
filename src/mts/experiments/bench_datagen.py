"""The bench's data-generation rows: views per second of the local pool, serial and at 2 workers,
and of each of bench.executors at 2 workers between two local runs (every overhead included).

Each timed data generation is a run of its own, composed from the bench's command line with its
size, workers, executor and an empty cache set on it, so its config is the one that ran."""

from __future__ import annotations

import json
import logging
import tempfile
import time

from mts.config.schema import RootConfig
from mts.core.errors import UserError

log = logging.getLogger(__name__)


def datagen_run(overrides: list[str], trajectories: int, workers: int, cache: str,
                executor: str | None = None) -> RootConfig:
    """The config of one timed data generation: the command line with these set."""
    from mts.pipeline.components import validated
    from mts.experiments.compose import changed_overrides, compose_overrides

    changes = {"dataset.n_trajectories": str(trajectories), "dataset.workers": str(workers),
               "paths.cache_dir": cache, "progress": "false"}
    if executor is not None:
        changes["executor"] = executor
    return validated(compose_overrides(changed_overrides(overrides, changes)))


def datagen_throughput(cfg: RootConfig, overrides: list[str], limit: float, results) -> None:
    """Views rendered per second by data generation (every overhead included): the local pool
    serial and at 2 workers, then each of bench.executors at 2 workers between two runs of the
    local pool at 2 workers."""
    from mts.pipeline.dataset import ensure_dataset

    # The run's own dataset by default: a cluster's start and stop (about 11-14 s on 2 cores) is
    # paid once per build, so a build smaller than the one the run makes understates Ray's rate.
    trajectories = cfg.bench.datagen_trajectories or cfg.dataset.n_trajectories

    def rate_of(workers: int, executor: str | None = None) -> tuple[float, dict]:
        with tempfile.TemporaryDirectory(prefix="mts-bench-") as cache:
            dcfg = datagen_run(overrides, trajectories, workers, cache, executor)
            t0 = time.perf_counter()
            path, _ = ensure_dataset(dcfg)
            wall = time.perf_counter() - t0
            meta = json.loads((path / "dataset.json").read_text())
        return meta["rendered_views"] / wall, {"samples_per_s": meta["n_samples"] / wall}

    results.add("datagen", "trajectories per timed run", trajectories, "trajectories")
    local = {}
    for workers in (1, 2):
        rate, extra = rate_of(workers)
        local[workers] = rate
        results.add("datagen", f"{workers} worker(s): views rendered per second", rate, "views/s")
        results.add("datagen", f"{workers} worker(s): ratio to the render limit", rate / limit, "x")
        results.add("datagen", f"{workers} worker(s): samples per second", extra["samples_per_s"], "samples/s")
    results.add("datagen", "2 workers over serial", local[2] / local[1], "x")
    before = local[2]
    for name in cfg.bench.executors:
        try:
            rate, _ = rate_of(2, name)
        except UserError as err:  # the executor's extra is not installed: say so, measure the rest
            log.warning("bench: executor %s not timed: %s", name, err)
            continue
        # The local pool again right after: the ratio is to the mean of the runs on either side,
        # so that a machine whose speed drifts during the bench (by up to 1.6x) does not skew it.
        after, _ = rate_of(2)
        results.add("datagen", f"executor {name}, 2 workers: views rendered per second", rate, "views/s")
        results.add("datagen", f"executor {name}, 2 workers over the local pool's", rate / ((before + after) / 2), "x")
        before = after

