"""A method file's keys checked against the keyword parameters of the factory its `_target_`
names: the factory's signature is the file's schema, so a method needs no schema of its own. The
same for the Lightning nodes (trainer, callbacks, logger) and their classes."""

from __future__ import annotations

import difflib
import inspect
import types
import typing
from typing import Any

from mts.core.checks import ConfigError, check_marks, require


def check_factory_keys(factory: Any, target: str, own: dict[str, Any], key: str) -> None:
    """A method file's keys `own` against its factory's (`factory`, named `target`) keyword parameters: each one a
    key the factory takes, every key it needs given, each of the type its annotation names and in
    the range an `Annotated[..., Within(low, high)]` gives. Checked before anything runs, so a
    misspelt key is one line instead of a TypeError after the training."""
    try:
        parameters = list(inspect.signature(factory).parameters.values())[1:]  # after the context
    except (TypeError, ValueError):
        raise ConfigError(f"{key}._target_={target!r} is invalid: not a function of (context, keys...)") from None
    _check_keys(factory, target, parameters, own, key, needed=True)


HYDRA_KEYS = ("_target_", "_partial_", "_recursive_", "_convert_", "_args_")  # instantiate's own


def check_class_keys(cls: Any, node: dict[str, Any], key: str) -> None:
    """A `_target_` node's keys against its class's constructor (a Lightning Trainer, callback or
    logger): each one a key it takes, of the type its annotation names. The arguments the code
    adds when it builds the node are not asked for."""
    target = node["_target_"]
    try:
        parameters = list(inspect.signature(cls).parameters.values())
    except (TypeError, ValueError):  # a builtin without a signature: its own error, when built
        return
    own = {k: v for k, v in node.items() if k not in HYDRA_KEYS}
    _check_keys(cls.__init__ if inspect.isclass(cls) else cls, target, parameters, own, key, needed=False)


def _check_keys(factory: Any, target: str, parameters: list[inspect.Parameter], own: dict[str, Any], key: str,
                needed: bool) -> None:
    try:
        hints = typing.get_type_hints(factory, include_extras=True)
    except Exception:  # noqa: BLE001 - names a user's module imports for type checkers only: types unchecked
        hints = {}
    named = {p.name: p for p in parameters if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
    unknown = sorted(set(own) - set(named))
    if unknown and not any(p.kind is p.VAR_KEYWORD for p in parameters):
        close = difflib.get_close_matches(unknown[0], named, n=1)
        raise ConfigError(f"{key}.{unknown[0]}={own[unknown[0]]!r} is invalid: not a key of {target}, "
                          + (f"did you mean {close[0]}?" if close else f"which takes {', '.join(named)}"))
    missing = [name for name, p in named.items() if p.default is p.empty and name not in own]
    if needed and missing:
        raise ConfigError(f"{key}.{missing[0]} is missing: {target} needs it")
    for name, value in own.items():
        if name in hints:
            _check_typed(value, hints[name], f"{key}.{name}")


def _check_typed(value: Any, hint: Any, key: str) -> None:
    """value of the type `hint` names (YAML's types: numbers, strings, booleans, null, lists and
    mappings; other annotations pass), then through its `Annotated` checks."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        arm = next((a for a in typing.get_args(hint) if _fits(value, a)), None)
        require(arm is not None, key, value, f"must be {_describe(hint)}")
        return _check_typed(value, arm, key)
    require(_fits(value, hint), key, value, f"must be {_describe(hint)}")
    check_marks(value, hint, key)


_PLAIN = {int: "an integer", float: "a number", str: "a string", bool: "true or false", type(None): "null"}
_PLURAL = {int: "integers", float: "numbers", str: "strings", bool: "booleans"}


def _fits(value: Any, hint: Any) -> bool:
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is typing.Annotated:
        return _fits(value, args[0])
    if origin in (typing.Union, types.UnionType):
        return any(_fits(value, a) for a in args)
    if hint is float:
        return type(value) in (int, float)
    if hint in _PLAIN:
        return type(value) is hint
    if hint is list or origin is list:
        return isinstance(value, list) and all(_fits(v, args[0]) for v in value) if args else isinstance(value, list)
    if hint is dict or origin is dict:
        return isinstance(value, dict)
    return True  # Any, Path or a class of the user's: not a YAML type to check


def _describe(hint: Any) -> str:
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is typing.Annotated:
        return _describe(args[0])
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_describe(a) for a in args)
    if origin is list and args:
        return f"a list of {_PLURAL.get(args[0], 'items of ' + _describe(args[0]))}"
    return _PLAIN.get(hint, "a list" if hint is list else "a mapping" if hint is dict else str(hint))
