"""`+experiment=scene_preview`: one scene drawn from trials.seed, its images, masks and layout."""

from __future__ import annotations

from pathlib import Path

from mts.config.schema import RootConfig
from mts.experiments.runner import Runner
from mts.pipeline.scene_preview import scene_preview


class PreviewRunner(Runner):
    def run(self, cfg: RootConfig, out_dir: Path) -> float:
        scene_preview(cfg, cfg.trials.seed, out_dir)
        return 0.0
