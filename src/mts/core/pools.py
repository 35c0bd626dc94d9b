"""Worker processes for independent simulations: spawned (no state inherited from the parent)."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from typing import Callable


def spawn_pool(workers: int, initializer: Callable | None = None, initargs: tuple = ()) -> ProcessPoolExecutor:
    """A pool of fresh interpreter processes. Spawned rather than forked: a forked child would share
    the parent's pybullet and torch state, and a result must not depend on what the parent did."""
    return ProcessPoolExecutor(workers, mp_context=get_context("spawn"), initializer=initializer,
                               initargs=initargs)
