"""Rerun a run folder's record (mts.config.record: `.hydra/config.yaml` and
`.hydra/overrides.yaml`, written by Hydra for a run and by `write_record` for a sub-run), here or
on another machine (where the record's paths, the cache's above all, must name the same folders:
give them absolute on a shared filesystem):

    python -m mts.experiments.record RUN_FOLDER NEW_FOLDER

runs the recorded config into NEW_FOLDER with the share of the CPUs the run had (a sweep job's:
a CPU training's thread count follows it), so with the cache named in the record reused the
rerun ends with the same bytes.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mts.config.record import read_cpu_share, read_record
from mts.core.errors import UserError


def rerun(folder: Path, out_dir: Path) -> float:
    """The recorded config run into `out_dir`, which gets its record from `run` once the config
    (its methods too) has passed the checks: a bad record writes nothing."""
    from mts.core.cpus import parallel_jobs, share_with_parallel_jobs
    from mts.experiments.run import run

    cfg, overrides = read_record(folder)
    before = parallel_jobs()
    share_with_parallel_jobs(read_cpu_share(folder))  # a sweep job's share: its training's thread count
    try:
        return run(cfg, out_dir, overrides)
    finally:
        share_with_parallel_jobs(before)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Rerun a run folder's recorded config into a new folder.")
    parser.add_argument("run_folder", type=Path)
    parser.add_argument("out_folder", type=Path)
    args = parser.parse_args(argv)
    from mts.cli.app import Stopped, stops_as_exceptions

    try:
        with stops_as_exceptions():  # Ctrl-C and SIGTERM unwind the run as on the command line
            rerun(args.run_folder, args.out_folder)
    except UserError as err:
        print(f"mts: {err}", file=sys.stderr)
        sys.exit(err.exit_code)
    except Stopped as stop:
        print(f"mts: {stop.said}; finished work is kept, rerun the same command to resume", file=sys.stderr)
        sys.exit(stop.exit_code)


if __name__ == "__main__":
    main()
