"""The range checks of the config schemas: each failure is one line naming the full key."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mts.core.components import check_fields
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
    """A number's range, as its field's or factory parameter's annotation:
    `Annotated[float, Within(0.0, 0.05)]`, `Within(0, open_low=True)` for > 0. Checked by
    `check_fields` (a schema's fields) and mts.config.factory_keys (a method factory's keys)."""

    low: float = -math.inf
    high: float = math.inf
    open_low: bool = False
    open_high: bool = False
    integer: bool = False

    def rule(self) -> str:
        if self.high == math.inf:
            return f"must be {'>' if self.open_low else '>='} {self.low}"
        return f"must lie in {'(' if self.open_low else '['}{self.low}, {self.high}{')' if self.open_high else ']'}"

    def check(self, value: Any, key: str) -> None:
        kind = "an integer" if self.integer else "a number"
        require(type(value) in ((int,) if self.integer else (int, float)), key, value, f"must be {kind}")
        above = value > self.low if self.open_low else value >= self.low
        below = value < self.high if self.open_high else value <= self.high
        require(above and below, key, value, self.rule())


@dataclass(frozen=True)
class Odd:
    """An odd integer (a morphology kernel)."""

    def check(self, value: Any, key: str) -> None:
        require(value % 2 == 1, key, value, "must be an odd number")


@dataclass(frozen=True)
class Length:
    """A list of `n` numbers (a position, a colour)."""

    n: int = 3

    def check(self, value: Any, key: str) -> None:
        vector(value, key, self.n)


@dataclass(frozen=True)
class Span:
    """A [low, high] pair within [lo, hi]."""

    lo: float = -math.inf
    hi: float = math.inf

    def check(self, value: Any, key: str) -> None:
        interval(value, key, self.lo, self.hi)


class OneOf:
    """A value among named choices: `Annotated[str, OneOf("sample", "trajectory")]`."""

    def __init__(self, *choices: Any) -> None:
        self.choices = choices

    def check(self, value: Any, key: str) -> None:
        require(value in self.choices, key, value, f"must be one of {', '.join(map(str, self.choices))}")


@dataclass(frozen=True)
class Each:
    """Every item of a list through `mark`."""

    mark: Any

    def check(self, value: Any, key: str) -> None:
        for item in value:
            try:
                self.mark.check(item, key)
            except ConfigError:
                require(False, key, list(value), f"every item {self.mark.rule()}")


def check_group(obj: Any, key: str) -> None:
    """A schema dataclass's values: each field's marks (mts.core.components.check_fields), then
    its `check(key)`, the rules that span its fields."""
    check_fields(obj, key)
    obj.check(key)


@dataclass(frozen=True)
class NonEmpty:
    """A method factory's list key that must hold at least one item: `Annotated[list[int], NonEmpty()]`."""

    def check(self, value: Any, key: str) -> None:
        require(len(value) > 0, key, value, "must hold at least one item")
