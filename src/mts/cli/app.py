"""`python -m mts.experiments +experiment=NAME [key=value ...]` (also `mts ...`), around any `run`.

A single run that fails for a reason the user can fix (a bad value, a damaged cache entry, a
file that is not what it claims to be) prints one line and exits with the error's status; Ctrl-C
prints one line and exits with 130 (a rerun resumes). In a sweep a failed job is recorded in
its `result.json` and returns NaN, so the other jobs carry on.
"""

from __future__ import annotations

import json
import logging
import math
import sys
from pathlib import Path
from typing import Callable, NoReturn

from omegaconf import DictConfig

from mts.config.files import CONF_DIR, available_experiments
from mts.core.cpus import share_with_parallel_jobs
from mts.core.errors import UserError
from mts.core.files import write_text

log = logging.getLogger("mts")
Run = Callable[[DictConfig, Path, list[str]], float]


def exit_with(err: UserError) -> NoReturn:
    prefix = "config error: " if err.exit_code == 2 else ""
    print(f"mts: {prefix}{err}", file=sys.stderr)
    sys.exit(err.exit_code)  # SystemExit passes through Hydra's guards (they catch Exception)


def check_experiment_names(argv: list[str]) -> None:
    """Fail in one line, listing what exists, when +experiment= names an unknown experiment."""
    known = available_experiments()
    for arg in argv:
        key, _, value = arg.partition("=")
        if key.lstrip("+~") != "experiment" or not value:
            continue
        for name in value.split(","):
            if name not in known:
                print(f"mts: unknown experiment '{name}'; available: {', '.join(known)}", file=sys.stderr)
                sys.exit(2)


def parallel_jobs(launcher: DictConfig) -> int:
    """How many jobs of this sweep share the machine at once: joblib's n_jobs (-1 = one per
    CPU); other launchers start jobs with CPUs of their own (SLURM sets each job's affinity)."""
    if "joblib" not in str(launcher.get("_target_", "")):
        return 1
    from mts.core.cpus import available_cpus

    n_jobs = int(launcher.get("n_jobs", 1) or 1)
    return available_cpus() if n_jobs < 0 else n_jobs


def run_job(run: Run, cfg: DictConfig, out_dir: Path, overrides: list[str], multirun: bool) -> float:
    """Run one Hydra job and record its outcome in `result.json`."""
    try:
        objective = run(cfg, out_dir, overrides)
    except UserError as err:
        if not multirun:
            exit_with(err)
        return record(out_dir, overrides, "failed", error=str(err))
    except Exception as err:  # noqa: BLE001 - a sweep records any failure and goes on
        if not multirun:
            raise
        log.exception("job failed: %s", " ".join(overrides))
        return record(out_dir, overrides, "failed", error=f"{type(err).__name__}: {err}")
    return record(out_dir, overrides, "ok", objective=objective)


def record(out_dir: Path, overrides: list[str], status: str, objective: float = math.nan,
           error: str | None = None) -> float:
    out_dir.mkdir(parents=True, exist_ok=True)
    result = {"status": status, "objective": None if math.isnan(objective) else objective,
              "overrides": overrides, "error": error}
    write_text(json.dumps(result, indent=2) + "\n", out_dir / "result.json")
    return objective


def command_line(run: Run) -> Callable[[], None]:
    """The console entry point that composes the config with Hydra and calls `run` on it."""
    import hydra
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    @hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="config")
    def hydra_entry(cfg: DictConfig) -> float:
        hydra_cfg = HydraConfig.get()
        multirun = hydra_cfg.mode == RunMode.MULTIRUN
        share_with_parallel_jobs(parallel_jobs(hydra_cfg.launcher) if multirun else 1)
        return run_job(run, cfg, Path(hydra_cfg.runtime.output_dir), list(hydra_cfg.overrides.task), multirun)

    def main() -> None:
        check_experiment_names(sys.argv[1:])
        try:
            hydra_entry()
        except KeyboardInterrupt:
            print("\nmts: interrupted; finished work is kept, rerun the same command to resume", file=sys.stderr)
            sys.exit(130)

    return main
