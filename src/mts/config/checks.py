"""The range checks of the config schemas: each failure is one line naming the full key."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mts.core.errors import ConfigError


def require(ok: bool, key: str, value: Any, rule: str) -> None:
    if not ok:
        raise ConfigError(f"{key}={value!r} is invalid: {rule}")


def in_range(value: Any, bounds: tuple[float, float], key: str, integer: bool = False) -> None:
    """value a number (an int if `integer`; never a bool) in [low, high]: for values read from
    files too, whose type nothing else has checked."""
    low, high = bounds
    require(type(value) in ((int,) if integer else (int, float)), key, value,
            f"must be {'an integer' if integer else 'a number'} in [{low}, {high}]")
    require(low <= value <= high, key, value, f"must lie in [{low}, {high}]")


def integers(value: Any, key: str) -> None:
    """value a non-empty list of ints (scene seeds read from a file: an empty or missing list would
    switch off the check that keeps evaluation seeds off the training data)."""
    require(isinstance(value, list) and len(value) > 0, key, value, "must be a non-empty list of integers")
    require(all(type(v) is int for v in value), key, next((v for v in value if type(v) is not int), None),
            "must be an integer (in a list of them)")


def one_name(value: Any, key: str) -> None:
    """value a string usable as one file or folder name: a cache key read from a file is joined to
    a cache path, and must not lead out of it."""
    require(isinstance(value, str) and not value.startswith(".") and not set(value) & set("/\\\0")
            and 0 < len(value.encode()) <= 255, key, value,
            "must be one folder name (a cache key; no leading '.', which marks unfinished entries)")


def dotted(value: Any, key: str) -> None:
    """value a dotted path (module.attribute) of a class the layer that uses it builds."""
    require(isinstance(value, str) and "." in value.strip(".") and " " not in value, key, value,
            "must be a dotted path (module.Class)")


def names_class(node: Any, key: str) -> None:
    """node a `_target_` node: a mapping whose `_target_` is a dotted path."""
    require(hasattr(node, "get") and node.get("_target_") is not None, key, node, "must name its class in _target_")
    dotted(node["_target_"], f"{key}._target_")


def positive(value: float, key: str) -> None:
    require(value > 0, key, value, "must be > 0")


def vector(value: list[float], key: str, length: int = 3) -> None:
    require(len(value) == length, key, list(value), f"must have {length} numbers")


def interval(value: list[float], key: str, lo: float = -math.inf, hi: float = math.inf) -> None:
    require(len(value) == 2, key, list(value), "must be [low, high]")
    require(value[0] <= value[1], key, list(value), "low must not exceed high")
    require(lo <= value[0] and value[1] <= hi, key, list(value), f"must lie within [{lo}, {hi}]")


def unit_interval(value: float, key: str, open_low: bool = False, open_high: bool = False) -> None:
    low_ok = value > 0 if open_low else value >= 0
    high_ok = value < 1 if open_high else value <= 1
    span = ("(" if open_low else "[") + "0, 1" + (")" if open_high else "]")
    require(low_ok and high_ok, key, value, f"must lie in {span}")


def workers_in_range(value: int, key: str) -> None:
    require(0 <= value <= 256, key, value, "must lie in [0, 256] (0 = one per available CPU)")


def creatable_dir(path: Path) -> bool:
    """The folder exists and is writable, or its nearest existing ancestor is a writable folder."""
    path = path.absolute()
    while not path.exists():
        path = path.parent
    return path.is_dir() and os.access(path, os.W_OK | os.X_OK)


@dataclass(frozen=True)
class Within:
    """The range of a method factory's number key, as its annotation: `Annotated[float,
    Within(0.0, 0.05)]`; the method file is checked against it before anything runs."""

    low: float
    high: float

    def check(self, value: Any, key: str) -> None:
        in_range(value, (self.low, self.high), key)


@dataclass(frozen=True)
class NonEmpty:
    """A method factory's list key that must hold at least one item: `Annotated[list[int], NonEmpty()]`."""

    def check(self, value: Any, key: str) -> None:
        require(len(value) > 0, key, value, "must hold at least one item")
