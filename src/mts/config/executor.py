"""The `executor` group's schema: where independent simulations run (mts.pipeline.executors)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from mts.config.world import typed_node


@dataclass
class ExecutorBase:
    """What every executor file holds: `_target_` names a dataclass of these fields and its own,
    with `check(key)` and `pool(requested, jobs, initializer, initargs)`, a context that hands
    out futures. Which executor ran never changes a result, so no cache key holds it."""

    _target_: str

    def check(self, key: str) -> None:
        pass


def typed_executor(node: Any, key: str = "executor") -> ExecutorBase:
    executor = typed_node(node, key, ExecutorBase, "an executor class (an ExecutorBase dataclass with pool())")
    executor.check(key)
    return executor
