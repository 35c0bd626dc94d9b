"""How a key's range is stated and checked, in every layer: the marks a schema field or a factory
parameter carries (`Annotated[float, Within(0, 1)]`), the walker that applies them, and the
helpers for values read from files. Each failure is one line naming the full key."""

from __future__ import annotations

import math
import os
import typing
from dataclasses import dataclass, is_dataclass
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


def vector(value: list[float], key: str, length: int = 3) -> None:
    require(len(value) == length, key, list(value), f"must have {length} numbers")


def interval(value: list[float], key: str, lo: float = -math.inf, hi: float = math.inf) -> None:
    require(len(value) == 2, key, list(value), "must be [low, high]")
    require(value[0] <= value[1], key, list(value), "low must not exceed high")
    require(lo <= value[0] and value[1] <= hi, key, list(value), f"must lie within [{lo}, {hi}]")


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
    `check_fields` (a schema's fields) and mts.core.factory_keys (a method factory's keys)."""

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
    """Every item of a list through `mark`; every value of a mapping, each under its own key."""

    mark: Any

    def check(self, value: Any, key: str) -> None:
        if hasattr(value, "items"):
            for name, item in value.items():
                self.mark.check(item, f"{key}.{name}")
            return
        for item in value:
            try:
                self.mark.check(item, key)
            except ConfigError:
                require(False, key, list(value), f"every item {self.mark.rule()}")


def check_marks(value: Any, hint: Any, key: str) -> None:
    """value through the marks of its annotation `hint` (`Annotated[type, mark, ...]`, each with
    `check(value, key)`); None passes where the type allows it (an optional key left unset)."""
    if typing.get_origin(hint) is not typing.Annotated:
        return
    if value is None and type(None) in typing.get_args(typing.get_args(hint)[0]):
        return
    for mark in hint.__metadata__:
        if callable(getattr(mark, "check", None)):
            mark.check(value, key)


def check_fields(obj: Any, key: str) -> None:
    """Every field of a schema dataclass against the marks its annotation carries (check_marks):
    the one place a value's own range is stated. A field that holds a schema dataclass, or a list
    of them, goes through check_group in turn. Rules that span fields stay in the class's `check`."""
    for name, hint in typing.get_type_hints(type(obj), include_extras=True).items():
        value, field_key = getattr(obj, name), f"{key}.{name}" if key else name
        check_marks(value, hint, field_key)
        if is_dataclass(value):
            check_group(value, field_key)
        elif isinstance(value, list):
            for i, item in enumerate(value):
                if is_dataclass(item):
                    check_group(item, f"{field_key}.{i}")


def check_group(obj: Any, key: str) -> None:
    """A schema dataclass's values: each field's marks, its nested groups' (check_fields), then
    its `check(key)` where it has one: the rules that span its fields."""
    check_fields(obj, key)
    if callable(getattr(obj, "check", None)):
        obj.check(key)


@dataclass(frozen=True)
class NonEmpty:
    """A method factory's list key that must hold at least one item: `Annotated[list[int], NonEmpty()]`."""

    def check(self, value: Any, key: str) -> None:
        require(len(value) > 0, key, value, "must hold at least one item")


@dataclass(frozen=True)
class Dotted:
    """A class's dotted path (module.Class), built by the layer that uses it."""

    def check(self, value: Any, key: str) -> None:
        dotted(value, key)


@dataclass(frozen=True)
class NamesClass:
    """A `_target_` node: a mapping whose `_target_` is a dotted path."""

    def check(self, value: Any, key: str) -> None:
        names_class(value, key)


@dataclass(frozen=True)
class FileAt:
    """A path to an existing file, or (`inside`) a folder holding that file."""

    inside: str = ""

    def check(self, value: Any, key: str) -> None:
        require((Path(value) / self.inside).is_file(), key, value,
                f"must be a folder holding {self.inside}" if self.inside else "must be an existing file")


@dataclass(frozen=True)
class WritableFolder:
    """A folder that exists and is writable, or can be created inside one."""

    def check(self, value: Any, key: str) -> None:
        require(bool(value), key, value, "must not be empty")
        require(creatable_dir(Path(value)), key, value, "must be a writable folder (or creatable inside one)")


@dataclass(frozen=True)
class Distinct:
    """A list that names each item once."""

    def check(self, value: Any, key: str) -> None:
        require(len(set(value)) == len(value), key, list(value), "must name each item once")


@dataclass(frozen=True)
class Holds:
    """A mapping that holds the key `name`."""

    name: str

    def check(self, value: Any, key: str) -> None:
        require(self.name in value, key, sorted(value), f"must hold {self.name}")
