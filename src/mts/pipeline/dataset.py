"""The training data stage (paper section 3.1): a cached dataset folder for the config.

The entry's key covers every value that changes the dataset's bytes and the format version.
"""

from __future__ import annotations

import logging
import time
from dataclasses import asdict
from pathlib import Path

from mts.config.content import DATASET_GROUPS, DATASET_KEYS, content_of
from mts.config.schema import RootConfig
from mts.config.setting import data_setting
from mts.core.cache import CacheEntry, fingerprint
from mts.pipeline.dataset_assembly import assemble, rendered_views
from mts.pipeline.dataset_simulation import simulate

log = logging.getLogger(__name__)

# Bump when the folder layout, the sampling rule or the rendering changes. 3: meshes in memory.
FORMAT_VERSION = 3
REBUILD = "python -m mts.experiments +experiment=datagen"


def content_config(cfg: RootConfig) -> dict:
    """Every config value that changes the dataset's bytes (mts.config.content)."""
    content = {name: content_of(asdict(getattr(cfg, name)), name) for name in DATASET_GROUPS}
    # The data's own scene and segmentation (dataset.scene and dataset.segmentation, else the
    # run's) are the content: a dataset drawn in the greenhouse has the key of a run whose scene
    # is the greenhouse, and the run's scene, where the data is not drawn, is no part of it.
    setting = data_setting(cfg)
    content["scene"] = content_of(asdict(setting.scene), "scene")
    content["segmentation"] = content_of(asdict(setting.segmentation), "segmentation")
    content["controller"] = content_of(asdict(setting.controller), "controller")  # w1 = 1, w2 = 0 always
    for name in ("scene", "segmentation"):
        del content["dataset"][name]
    camera = content["camera"]  # the cameras 3DMTS uses, not the names of the layouts it could
    camera["cameras"] = camera.pop("layouts")[camera.pop("layout")]
    content["eligibility"] = {key.split(".", 1)[1]: getattr(cfg.trials, key.split(".", 1)[1]) for key in DATASET_KEYS}
    return content


def dataset_fingerprint(cfg: RootConfig) -> str:
    return fingerprint({"format": FORMAT_VERSION, **content_config(cfg)})


def ensure_dataset(cfg: RootConfig) -> tuple[Path, bool]:
    """The dataset folder for this config, checked against its manifest or built. Returns
    (path, cache hit)."""
    key = dataset_fingerprint(cfg)
    entry = CacheEntry(Path(cfg.paths.cache_dir), "datasets", key, REBUILD)
    if not entry.is_complete():
        with entry.locked():
            if not entry.is_complete():  # else another process finished it while we waited
                _build(cfg, entry)
                return entry.final, False
            entry.tidy()
    return entry.verify(), True


def _build(cfg: RootConfig, entry: CacheEntry) -> None:
    target, work = entry.start()
    resumed = len(list(work.glob("seeds/*/done.json")))
    if resumed:
        log.info("resuming dataset %s: %d seeds already simulated", entry.key, resumed)
    t0 = time.perf_counter()
    selector = simulate(cfg, work)
    meta = {"fingerprint": entry.key, "format": FORMAT_VERSION, "config": content_config(cfg),
            "rendered_views": rendered_views(selector.scanned())}
    n_samples = assemble(cfg, work, target, selector.chosen, selector.skipped, meta)
    wall = time.perf_counter() - t0
    entry.publish()
    log.info("dataset %s: %d trajectories, %d samples, skipped %s; %.1f s, %.1f samples/s", entry.key,
             len(selector.chosen), n_samples, dict(sorted(selector.skipped.items())), wall, n_samples / wall)

