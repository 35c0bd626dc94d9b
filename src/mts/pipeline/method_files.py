"""A run's methods checked before any work: each `method.<name>` node the run names, against its
factory's signature (mts.core.factory_keys) and its hooks, and the rules across the list. The
layer that builds the methods imports their factories; the config layer imports none."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mts.core.checks import require
from mts.core.factory_keys import check_factory_keys
from mts.config.methods import COMMON_KEYS, RECIPES, MethodSpec, named_methods, recipe_changes
from mts.core.components import importable


def read_method(name: str, run_config: Any, listed_in: str = "evaluation.methods") -> MethodSpec:
    """The run's `method.<name>` node as a MethodSpec, every key checked (its factory's, its hooks',
    a prepare hook's own check) before any work."""
    composed = run_config.method
    require(name in composed, listed_in, name,
            f"no such method in the run's method node (a file method/{name}.yaml joins "
            f"with +method@method.{name}={name}); available: {', '.join(composed)}")
    spec_node = composed[name]
    key = f"method.{name}"
    require(isinstance(spec_node, dict), key, type(spec_node).__name__, "must be a mapping")
    for common in COMMON_KEYS:
        require(common in spec_node, key, sorted(spec_node), f"must have the key {common}")
    require(spec_node["name"] == name, f"{key}.name", spec_node["name"], f"must be the file's name, {name}")
    require(isinstance(spec_node["label"], str) and spec_node["label"] != "", f"{key}.label", spec_node["label"],
            "must be a non-empty string")
    window = spec_node["grad_window"]
    require(isinstance(window, int) and not isinstance(window, bool) and window >= 1, f"{key}.grad_window", window,
            "must be an integer >= 1")
    spec = MethodSpec(spec_node["name"], spec_node["label"], window, spec_node)
    require((spec.prepare is None) == (spec.read_prepared is None), f"{key}.read_prepared", spec.read_prepared,
            "must name the callable that reads the prepare result back (trial workers get it from the run "
            "folder), exactly where `prepare` is set")
    if spec.learned:
        for own in ("checkpoint", "recipe"):
            require(own in spec_node, key, sorted(spec_node), "a learned method needs both keys checkpoint and recipe")
        require(spec.recipe is None or spec.recipe in RECIPES, f"{key}.recipe", spec.recipe,
                f"must be null or one of {', '.join(RECIPES)}")
        if spec.checkpoint is not None:
            require(Path(spec.checkpoint).is_file(), f"{key}.checkpoint", spec.checkpoint,
                    "must be an existing checkpoint file")
        recipe_changes(spec_node, run_config, key)  # checked before any work
    factory = importable(spec_node["_target_"], f"{key}._target_")
    check_factory_keys(factory, spec_node["_target_"], spec.own_keys(), key)  # a misspelt factory or key fails now
    hooks = {hook: importable(spec_node[hook], f"{key}.{hook}")  # as does a misspelt hook, not after a training
             for hook in ("prepare", "read_prepared") if spec_node.get(hook) is not None}
    check = getattr(hooks.get("prepare"), "check", None)
    if callable(check):  # a prepare hook's own checks of the file, before any work (ensemble_for's seeds)
        check(run_config, spec)
    return spec


def load_methods(run_config: Any, key: str = "evaluation.methods") -> list[MethodSpec]:
    """The methods the run's `key` names, each checked (read_method), in the order given, with the
    checks that span them: no method twice, the reference among them, every learned method with
    a model. A run loads each once, before any work."""
    evaluation = run_config.evaluation
    names, reference = named_methods(run_config, key), evaluation.reference
    require(len(names) >= 1, key, names, "must name at least one method")
    twice = sorted({n for n in names if names.count(n) > 1})
    require(not twice, key, names, f"must name each method once ({', '.join(twice)} twice)")
    require(reference in names, "evaluation.reference", reference, f"must be one of {key} ({', '.join(names)})")
    specs = [read_method(name, run_config, key) for name in names]
    for spec in specs:
        if spec.learned:
            require(spec.checkpoint is not None or spec.recipe is not None or evaluation.checkpoint is not None,
                    f"method.{spec.name}", "checkpoint: null, recipe: null",
                    "a learned method needs a checkpoint or a recipe (or evaluation.checkpoint)")
    return specs
