"""`python -m mts.experiments +experiment=NAME [key=value ...]` (also `mts ...`), around any `run`.

A single run that fails for a reason the user can fix (a bad value, a damaged cache entry, a
file that is not what it claims to be) prints one line and exits with the error's status; Ctrl-C
prints one line and exits with 130, SIGTERM (a scheduler's stop) likewise with 143: the workers
and the training child are gone first, and a rerun resumes. In a sweep a failed job is recorded in
its `result.json` and returns NaN, so the other jobs carry on.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
import shutil
import signal
import sys
import time
from pathlib import Path
from typing import Callable, Iterator, NoReturn

from omegaconf import DictConfig

from mts.cli.sweep_jobs import parallel_jobs
from mts.core.conf_files import CONF_DIR
from mts.core.run_record import RECORD_ONLY, RESULT
from mts.core.cpus import share_with_parallel_jobs
from mts.core.errors import UserError, user_error_of
from mts.core.files import write_text

log = logging.getLogger("mts")
Run = Callable[[DictConfig, Path, list[str]], float]


class Stopped(BaseException):
    """Ctrl-C or SIGTERM, raised by the command line's own handler where the main thread is, so
    that the run unwinds: every pool and child process is stopped on the way out. Not a
    KeyboardInterrupt: Lightning's fit, for one, catches that and ends the process with a silent
    exit(1), so no library between here and the signal gets to turn a stop into a failure."""

    exit_code: int
    said: str


class Interrupted(Stopped):
    exit_code, said = 130, "interrupted"


class Terminated(Stopped):
    exit_code, said = 143, "terminated (SIGTERM)"


_STOPS = {signal.SIGINT: Interrupted, signal.SIGTERM: Terminated}


@contextlib.contextmanager
def stops_as_exceptions() -> Iterator[None]:
    """In the block, the first Ctrl-C raises `Interrupted` and the first SIGTERM `Terminated`.
    After a first stop, a SIGTERM (a scheduler repeating itself) is ignored, so that it does not
    cut the clean-up short, and a Ctrl-C (a person who will not wait) is a KeyboardInterrupt;
    this holds even where a library puts this handler back while it unwinds (Lightning's fit
    restores every handler it found). Ctrl-C is left alone where it is ignored (a background job
    of a shell), as it would be without the block. The handlers before it are back after it."""
    stopped = False

    def on_stop(signum: int, frame: object) -> None:
        nonlocal stopped
        if stopped:
            if signum == signal.SIGINT:
                raise KeyboardInterrupt
            return
        stopped = True
        raise _STOPS[signum]()

    before = {signum: signal.getsignal(signum) for signum in _STOPS}
    if before[signal.SIGINT] is signal.default_int_handler:
        signal.signal(signal.SIGINT, on_stop)
    signal.signal(signal.SIGTERM, on_stop)
    try:
        yield
    finally:
        for signum, handler in before.items():
            if handler is not None:  # None: a handler set outside Python, which cannot be put back
                signal.signal(signum, handler)


def exit_with(err: UserError) -> NoReturn:
    prefix = "config error: " if err.exit_code == 2 else ""
    print(f"mts: {prefix}{err}", file=sys.stderr)
    sys.exit(err.exit_code)  # SystemExit passes through Hydra's guards (they catch Exception)


_CONFIG_DIR_FLAGS = ("-cd", "--config-dir")  # a folder of the user's configs: composed with, not skipped


def config_dirs(argv: list[str]) -> list[str]:
    """The folders -cd/--config-dir add to the search path, given as `--config-dir DIR` or
    `--config-dir=DIR`."""
    dirs = []
    for i, arg in enumerate(argv):
        flag, eq, value = arg.partition("=")
        if flag in _CONFIG_DIR_FLAGS:
            dirs.append(value if eq else argv[i + 1] if i + 1 < len(argv) else "")
    return dirs


def _one_line(err: Exception) -> str:
    """Hydra's composition errors in one line: the first line, and the available options if listed."""
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    options = []
    if "Available options" in str(err):
        block = str(err).split("Available options", 1)[1].split("Config search path", 1)[0]
        options = [line.strip() for line in block.splitlines()[1:] if line.strip()]
    shown = lines if lines and lines[0].startswith("Ambiguous value") else lines[:2]
    message = "; ".join(line.rstrip(".") for line in shown) if not options else \
        f"{lines[0]}; available: {', '.join(options)}"
    return message.removeprefix("In 'hydra/config': ").removeprefix("In 'config': ")


def _yaml_error_line(err: Exception) -> str:
    """A YAML parser's error as `FILE line N: not valid YAML (what it found)`."""
    mark = getattr(err, "problem_mark", None) or getattr(err, "context_mark", None)
    problem = getattr(err, "problem", None) or type(err).__name__
    where = f"{mark.name} line {mark.line + 1}" if mark is not None else "a config file"
    return f"{where}: not valid YAML ({problem})"


def check_config_dirs(argv: list[str]) -> None:
    """A --config-dir that is not a folder is one line, before Hydra's four."""
    for folder in config_dirs(argv):
        if not Path(folder).is_dir():
            print(f"mts: config error: --config-dir={folder!r} is invalid: not a folder", file=sys.stderr)
            sys.exit(2)


@contextlib.contextmanager
def composition_errors_in_one_line() -> Iterator[None]:
    """Hydra composes the config once; an unknown key, group option or experiment, a malformed
    value or a config file that is not YAML is one line with status 2 instead of Hydra's several
    (Hydra hands its errors on when HYDRA_FULL_ERROR is set, which the user may set to see all)."""
    import yaml
    from hydra.errors import HydraException

    asked = os.environ.get("HYDRA_FULL_ERROR")
    os.environ["HYDRA_FULL_ERROR"] = "1"
    try:
        yield
    except HydraException as err:
        if asked == "1":
            raise
        print(f"mts: {_one_line(err)}", file=sys.stderr)
        sys.exit(2)
    except yaml.YAMLError as err:
        if asked == "1":
            raise
        print(f"mts: config error: {_yaml_error_line(err)}", file=sys.stderr)
        sys.exit(2)
    finally:
        if asked is None:
            os.environ.pop("HYDRA_FULL_ERROR", None)
        else:
            os.environ["HYDRA_FULL_ERROR"] = asked


def run_job(run: Run, cfg: DictConfig, out_dir: Path, overrides: list[str], multirun: bool) -> float:
    """Run one Hydra job and record its outcome and wall time in `result.json`."""
    t0 = time.perf_counter()
    try:
        try:
            objective = run(cfg, out_dir, overrides)
        except OSError as err:
            raise (user_error_of(err) or err) from None
    except UserError as err:
        if not multirun:
            remove_if_empty(out_dir)
            exit_with(err)
        return record(out_dir, overrides, "failed", time.perf_counter() - t0, error=str(err))
    except Exception as err:  # noqa: BLE001 - a sweep records any failure and goes on
        if not multirun:
            raise
        log.exception("job failed: %s", " ".join(overrides))
        return record(out_dir, overrides, "failed", time.perf_counter() - t0, error=f"{type(err).__name__}: {err}")
    return record(out_dir, overrides, "ok", time.perf_counter() - t0, objective=objective)


def remove_if_empty(out_dir: Path) -> None:
    """A single run that failed on bad input leaves no run folder behind when it holds only its
    record (Hydra's config copy, the log, the methods it would have run), nor the empty folders
    above it."""
    if not out_dir.is_dir() or not {p.name for p in out_dir.iterdir()} <= RECORD_ONLY:
        return
    shutil.rmtree(out_dir, ignore_errors=True)
    cwd = Path.cwd().resolve()
    parent = out_dir.resolve().parent
    while parent != cwd and cwd in parent.parents and not any(parent.iterdir()):
        parent.rmdir()
        parent = parent.parent


def record(out_dir: Path, overrides: list[str], status: str, wall_s: float, objective: float = math.nan,
           error: str | None = None) -> float:
    out_dir.mkdir(parents=True, exist_ok=True)
    result = {"status": status, "objective": None if math.isnan(objective) else objective,
              "overrides": overrides, "error": error, "wall_s": round(wall_s, 3)}
    write_text(json.dumps(result, indent=2) + "\n", out_dir / RESULT)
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
        try:
            check_config_dirs(sys.argv[1:])
            with stops_as_exceptions(), composition_errors_in_one_line():
                hydra_entry()
        except Stopped as stop:
            _say_stopped(stop.said, stop.exit_code)
        except KeyboardInterrupt:  # Ctrl-C before the handler is in place, or a second one
            _say_stopped(Interrupted.said, Interrupted.exit_code)

    return main


def _say_stopped(said: str, exit_code: int) -> NoReturn:
    print(f"\nmts: {said}; finished work is kept, rerun the same command to resume", file=sys.stderr)
    sys.exit(exit_code)
