"""A user's own kind of experiment, outside `mts`: how hidden the fruit is at the start of the
first `trials.n_trials` eligible scenes, and how many seeds were skipped on the way.

It is a YAML file (conf/experiment/occlusion_census.yaml) and this class: a Runner with its own
checks (`check`, before any work) and its `run` (the validated config and the run folder in, a
float out for sweepers).
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

from mts.core.checks import require
from mts.config.schema import RootConfig
from mts.config.setting import data_setting
from mts.experiments.runner import Runner
from mts.sim.scenarios import eligible_trials


class OcclusionCensus(Runner):
    def __init__(self, bins: int) -> None:
        self.bins = bins

    def check(self, cfg: RootConfig, folders: list[Path]) -> None:
        require(1 <= self.bins <= 100, "runner.bins", self.bins, "must lie in [1, 100]")

    def run(self, cfg: RootConfig, out_dir: Path) -> float:
        setting = data_setting(cfg)
        skipped: Counter = Counter()
        rows = []
        for trial in eligible_trials(cfg, setting, cfg.trials.seed, skipped, cfg.trials.n_trials):
            with trial.scene:
                rows.append({"seed": trial.scene.layout.seed, "start_occlusion": round(trial.start_occlusion, 4)})
        width = 1.0 / self.bins
        counts = Counter(min(int(row["start_occlusion"] / width), self.bins - 1) for row in rows)
        census = {"scenes": rows, "skipped": dict(sorted(skipped.items())),
                  "histogram": [counts.get(i, 0) for i in range(self.bins)]}
        (out_dir / "census.json").write_text(json.dumps(census, indent=2) + "\n")
        return sum(row["start_occlusion"] for row in rows) / len(rows)
