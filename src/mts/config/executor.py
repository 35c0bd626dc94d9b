"""The `executor` group's schema: where independent simulations run (mts.pipeline.executors)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class ExecutorBase:
    """What every executor file holds: `_target_` names a dataclass of these fields and its own,
    with `check(key)` and `pool(requested, jobs, initializer, initargs)`, a context that hands
    out futures. Which executor ran never changes a result, so no cache key holds it."""

    _target_: str

    def check(self, key: str) -> None:
        pass
