"""`+experiment=paper`: both evaluation series, Fig. 3, and report.md beside the paper's numbers.

Each series is composed by Hydra from its own experiment file and the command line's overrides,
exactly as `+experiment=<series> <overrides>` would be, so group overrides (`renderer=egl`) and
deletions (`~key`) reach both series.
"""

from __future__ import annotations

import contextlib
import logging
from pathlib import Path

from omegaconf import DictConfig

log = logging.getLogger(__name__)


@contextlib.contextmanager
def _hydra_ready():
    """Inside the command line Hydra is set up already; elsewhere (tests, scripts) set it up here."""
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from mts.config.files import CONF_DIR

    if GlobalHydra.instance().is_initialized():
        yield
    else:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            yield


def series_configs(paper_series: list[str], overrides: list[str]) -> dict[str, DictConfig]:
    """Each series' config: its experiment file, then the user's overrides (the paper's own
    `+experiment=` left out)."""
    from hydra import compose

    user = [o for o in overrides if o.lstrip("+~").partition("=")[0] != "experiment"]
    with _hydra_ready():
        return {name: compose(config_name="config", overrides=[f"+experiment={name}", *user])
                for name in paper_series}


def run_paper(cfg: DictConfig, out_dir: Path, overrides: list[str]) -> float:
    from mts.analysis.paper_report import write_report
    from mts.experiments.run import run

    objectives = []
    for name, series_cfg in series_configs(list(cfg.paper_series), overrides).items():
        log.info("paper: running %s", name)
        objectives.append(run(series_cfg, out_dir / name))
    write_report(out_dir, list(cfg.paper_series))
    return max(objectives)
