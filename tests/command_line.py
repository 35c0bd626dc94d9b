"""The command line run in this test process: `python -m mts.experiments ARGS`'s `main()`, from a
folder, with its exit status and what it printed to stderr.

For rows whose subject is a message and a status (a bad file, a bad value), not a process: the
imports, several seconds a command, are paid once per test process instead of once per row. What
the run sets up for itself is put back afterwards (Hydra's global state and log handlers, the
Ctrl-C and SIGTERM handlers, torch's thread count, the working folder), so the next test starts as before.
Rows about processes (resource limits, sweeps' workers, signals from outside the test process) run
the real command line."""

from __future__ import annotations

import contextlib
import io
import logging
import os
import signal
import sys
from dataclasses import dataclass
from pathlib import Path


@dataclass
class Finished:
    returncode: int
    stderr: str
    stdout: str = ""


@contextlib.contextmanager
def _put_back_what_a_run_sets():
    import torch
    from hydra.core.global_hydra import GlobalHydra

    root = logging.getLogger()
    handlers, level = list(root.handlers), root.level
    loggers = {name: (lg.level, list(lg.handlers), lg.propagate)
               for name, lg in logging.Logger.manager.loggerDict.items() if isinstance(lg, logging.Logger)}
    stops = {signum: signal.getsignal(signum) for signum in (signal.SIGINT, signal.SIGTERM)}
    threads, cwd, argv = torch.get_num_threads(), os.getcwd(), sys.argv
    environ = dict(os.environ)
    try:
        yield
    finally:
        GlobalHydra.instance().clear()
        for handler in root.handlers:
            if handler not in handlers:
                handler.close()
        root.handlers[:], root.level = handlers, level
        for name, (lvl, hs, propagate) in loggers.items():
            lg = logging.getLogger(name)
            lg.level, lg.handlers[:], lg.propagate = lvl, hs, propagate
        for signum, handler in stops.items():
            signal.signal(signum, handler)
        torch.set_num_threads(threads)
        os.chdir(cwd)
        sys.argv = argv
        os.environ.clear()
        os.environ.update(environ)


def run_command_line(cwd: Path, args: list[str]) -> Finished:
    """`python -m mts.experiments *args` from `cwd`, in this process."""
    from mts.experiments.__main__ import main

    err, out = io.StringIO(), io.StringIO()
    with _put_back_what_a_run_sets():
        os.chdir(cwd)
        sys.argv = ["mts.experiments", *args]
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
                main()
            code = 0
        except SystemExit as stopped:
            code = stopped.code if isinstance(stopped.code, int) else 1
    return Finished(code, err.getvalue(), out.getvalue())
