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

from mts.core.checks import require
from mts.core.components import importable
from mts.pipeline.components import validated
from mts.pipeline.method_files import load_methods
from mts.core.conf_files import available_experiments, experiment_runner, running_search_path
from mts.core.run_record import write_record
from mts.config.schema import RootConfig
from mts.experiments.compose import changed_overrides, compose_overrides
from mts.experiments.runner import Runner, recorded_overrides
from mts.experiments.series import SeriesRunner, run_series

log = logging.getLogger(__name__)


class PaperRunner(Runner):
    def check(self, cfg: RootConfig, folders: list[Path]) -> None:
        """The paper runs series experiments, each as its own command line would: one that is not
        a series (the paper itself, say) would have the paper run itself again."""
        known = available_experiments(tuple(folders))
        for name in cfg.paper_series:
            require(name in known, "paper_series", name, f"must name experiments among {', '.join(known)}")
            target = experiment_runner(name, folders)
            runner = importable(target, f"paper_series: {name}'s runner._target_")
            require(isinstance(runner, type) and issubclass(runner, SeriesRunner), "paper_series", name,
                    f"must name series experiments (runner: series); {name} composes to runner {target}")

    def run(self, cfg: RootConfig, out_dir: Path) -> float:
        return run_paper(cfg, out_dir, recorded_overrides(out_dir))


def series_overrides(name: str, overrides: list[str]) -> list[str]:
    """A series' command line: its experiment file, then the user's overrides (the paper's own
    `+experiment=` replaced)."""
    return changed_overrides(overrides, {"experiment": name})


def series_configs(paper_series: list[str], overrides: list[str]) -> dict[str, DictConfig]:
    """Each series' config, as its command line composes it."""
    return {name: compose_overrides(series_overrides(name, overrides)) for name in paper_series}


def run_paper(cfg: RootConfig, out_dir: Path, overrides: list[str]) -> float:
    from mts.analysis.paper_report import write_report

    composed = series_configs(list(cfg.paper_series), overrides)
    # Every series checked before anything is written.
    checked = {name: validated(c) for name, c in composed.items()}
    for series in checked.values():
        SeriesRunner().check(series, running_search_path())
        load_methods(series)
    objectives = []
    for name, series_cfg in composed.items():
        log.info("paper: running %s", name)
        write_record(series_cfg, series_overrides(name, overrides), out_dir / name)
        objectives.append(run_series(checked[name], out_dir / name))
    write_report(out_dir, list(cfg.paper_series))
    return max(objectives)
