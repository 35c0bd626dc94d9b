"""`+experiment=paper`: both evaluation series, Fig. 3, and report.md beside the paper's numbers.

Each series is composed by Hydra from its own experiment file and the command line's overrides,
exactly as `+experiment=<series> <overrides>` would be, so group overrides (`renderer=egl`) and
deletions (`~key`) reach both series. Each series' folder records its config and overrides as
a run's does (`.hydra/`), so it reruns alone from there (`mts.experiments.record`).
"""

from __future__ import annotations

import logging
from pathlib import Path

from omegaconf import DictConfig

from mts.config.schema import validate_config
from mts.experiments.compose import changed_overrides, compose_overrides
from mts.config.record import write_record

log = logging.getLogger(__name__)


def series_overrides(name: str, overrides: list[str]) -> list[str]:
    """A series' command line: its experiment file, then the user's overrides (the paper's own
    `+experiment=` replaced)."""
    return changed_overrides(overrides, {"experiment": name})


def series_configs(paper_series: list[str], overrides: list[str]) -> dict[str, DictConfig]:
    """Each series' config, as its command line composes it."""
    return {name: compose_overrides(series_overrides(name, overrides)) for name in paper_series}


def run_paper(cfg: DictConfig, out_dir: Path, overrides: list[str]) -> float:
    from mts.analysis.paper_report import write_report
    from mts.experiments.series import run_series

    composed = series_configs(list(cfg.paper_series), overrides)
    checked = {name: validate_config(c) for name, c in composed.items()}  # every series, before anything is written
    objectives = []
    for name, series_cfg in composed.items():
        log.info("paper: running %s", name)  # a series experiment (RootConfig.check_paper)
        write_record(series_cfg, series_overrides(name, overrides), out_dir / name)
        objectives.append(run_series(checked[name], out_dir / name))
    write_report(out_dir, list(cfg.paper_series))
    return max(objectives)
