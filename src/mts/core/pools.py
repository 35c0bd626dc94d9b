"""Worker processes for independent simulations: spawned (no state inherited from the parent)."""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import signal
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from typing import Callable, Iterator


def _start_worker(initializer: Callable | None, initargs: tuple) -> None:
    leave_stopping_to_parent()
    if initializer is not None:
        initializer(*initargs)


def leave_stopping_to_parent() -> None:
    """In a worker or child process: Ctrl-C and SIGTERM (a terminal or a scheduler sends them to
    the whole process group) are the parent's to handle: it stops its children itself, so none
    prints a traceback or breaks the pool before the parent has said why. And the child dies
    with its parent, so a killed run leaves no orphan writing beside its rerun."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    die_with_parent()


def die_with_parent() -> None:
    """Ask Linux to kill this process when its parent dies (no-op elsewhere)."""
    if sys.platform.startswith("linux"):
        PR_SET_PDEATHSIG = 1
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)


@contextlib.contextmanager
def spawn_pool(workers: int, initializer: Callable | None = None,
               initargs: tuple = ()) -> Iterator[ProcessPoolExecutor]:
    """A pool of fresh interpreter processes. Spawned rather than forked: a forked child would share
    the parent's pybullet and torch state, and a result must not depend on what the parent did.
    If the block fails or is interrupted, the workers are killed at once instead of finishing
    their jobs (whatever they finished is already stored)."""
    before = set(multiprocessing.active_children())
    pool = ProcessPoolExecutor(workers, mp_context=get_context("spawn"), initializer=_start_worker,
                               initargs=(initializer, initargs))
    try:
        yield pool
    except BaseException:
        stop_workers(pool, before)
        raise
    pool.shutdown(wait=True)


def stop_workers(pool: ProcessPoolExecutor, older: set) -> None:
    """Kill the pool's workers and wait until they are gone. Ctrl-C can land while the pool is
    starting a worker, after multiprocessing registered the process but before the pool did; a
    worker missed that way would keep this process waiting for it at exit. So every child
    process started since the pool was made is killed too (``older`` are those from before),
    and each is reaped before the pool is shut down. The pool's own thread may reap a killed
    worker at the same moment, and then `join` can return before the exit code is known, leaving
    the dead worker listed as a child; so each is waited for until its exit code is known. With
    every worker gone, the shutdown waits for the pool's thread, which settles the futures the
    workers held (as broken) and cancels the queued ones."""
    newer = [p for p in multiprocessing.active_children() if p not in older]
    workers = {id(p): p for p in [*getattr(pool, "_processes", {}).values(), *newer]}
    for process in workers.values():
        process.kill()
    deadline = time.monotonic() + 10
    for process in workers.values():
        while process.exitcode is None and time.monotonic() < deadline:
            process.join(timeout=0.05)
    gone = all(process.exitcode is not None for process in workers.values())
    pool.shutdown(wait=gone, cancel_futures=True)  # never waits on a worker that would not die
