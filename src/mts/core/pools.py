"""Worker processes for independent simulations: spawned (no state inherited from the parent)."""

from __future__ import annotations

import contextlib
import ctypes
import signal
import sys
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from typing import Callable, Iterator


def _start_worker(initializer: Callable | None, initargs: tuple) -> None:
    # Ctrl-C is the parent's to handle: it stops the workers itself, so none prints a traceback;
    # and a worker dies with its parent, so a killed run leaves no orphan writing beside its rerun.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent()
    if initializer is not None:
        initializer(*initargs)


def die_with_parent() -> None:
    """Ask Linux to kill this process when its parent dies (no-op elsewhere)."""
    if sys.platform.startswith("linux"):
        PR_SET_PDEATHSIG = 1
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)


@contextlib.contextmanager
def spawn_pool(workers: int, initializer: Callable | None = None, initargs: tuple = ()) -> Iterator[ProcessPoolExecutor]:
    """A pool of fresh interpreter processes. Spawned rather than forked: a forked child would share
    the parent's pybullet and torch state, and a result must not depend on what the parent did.
    If the block fails or is interrupted, the workers are killed at once instead of finishing
    their jobs (whatever they finished is already stored)."""
    pool = ProcessPoolExecutor(workers, mp_context=get_context("spawn"), initializer=_start_worker,
                               initargs=(initializer, initargs))
    try:
        yield pool
    except BaseException:
        for process in list(getattr(pool, "_processes", {}).values()):
            process.kill()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
