"""Objects named in config by a dotted path (`_target_`): imported and built, each failure one
line naming the key. The layer that uses a kind of object builds it (mts.pipeline.components for
a run's scenes, target rules and executor); the config layer itself imports none of them."""

from __future__ import annotations

import importlib
from typing import Any

from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

from mts.core.checks import check_group
from mts.core.errors import ConfigError


def locate(path: str) -> Any:
    """The object a dotted path names (module.attribute), imported."""
    module, _, attribute = path.rpartition(".")
    return getattr(importlib.import_module(module), attribute)


def importable(path: Any, key: str) -> Any:
    """`locate(path)`, or a one-line ConfigError naming the key (a user's module may raise anything)."""
    try:
        return locate(path)
    except Exception as err:  # noqa: BLE001 - whatever importing a user's module raises
        reason = " ".join(str(err).split()) or type(err).__name__
        raise ConfigError(f"{key}={path!r} is invalid: cannot import it "
                          f"({type(err).__name__}: {reason[:200]})") from None


def structured(cls: type, node: Any, key: str) -> Any:
    """The node built as dataclass `cls`, every key type-checked; a failure is one line naming it."""
    try:
        return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(cls), node))
    except OmegaConfBaseException as err:
        inner = getattr(err, "full_key", None)
        raise ConfigError(f"{key}{'.' + inner if inner else ''}: {str(getattr(err, 'msg', err)).splitlines()[0]}") \
            from None


def typed_node(node: Any, key: str, base: type, what: str) -> Any:
    """A `_target_` node built as the dataclass it names (a subclass of `base`), every key
    type-checked, then through check_group (its fields' marks, then its own `check(key)`)."""
    if not (isinstance(node, dict) and isinstance(node.get("_target_"), str)):
        raise ConfigError(f"{key}={node!r} is invalid: must name its class in _target_")
    cls = importable(node["_target_"], f"{key}._target_")
    if not (isinstance(cls, type) and issubclass(cls, base)):
        raise ConfigError(f"{key}._target_={node['_target_']!r} is invalid: must name {what}")
    built = structured(cls, node, key)
    check_group(built, key)
    return built
