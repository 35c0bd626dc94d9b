"""`+experiment=paper`: both evaluation series, Fig. 3, and report.md beside the paper's numbers.

Each series is composed by Hydra from its own experiment file and the command line's overrides,
exactly as `+experiment=<series> <overrides>` would be, so group overrides (`renderer=egl`) and
deletions (`~key`) reach both series.
"""

from __future__ import annotations

import logging
from pathlib import Path

from omegaconf import DictConfig

from mts.experiments.compose import compose_config

log = logging.getLogger(__name__)


def series_configs(paper_series: list[str], overrides: list[str]) -> dict[str, DictConfig]:
    """Each series' config: its experiment file, then the user's overrides (the paper's own
    `+experiment=` replaced)."""
    return {name: compose_config(overrides, "experiment", name) for name in paper_series}


def run_paper(cfg: DictConfig, out_dir: Path, overrides: list[str]) -> float:
    from mts.analysis.paper_report import write_report
    from mts.experiments.run import run

    objectives = []
    for name, series_cfg in series_configs(list(cfg.paper_series), overrides).items():
        log.info("paper: running %s", name)
        objectives.append(run(series_cfg, out_dir / name))
    write_report(out_dir, list(cfg.paper_series))
    return max(objectives)
