"""Method files: `conf/method/<name>.yaml`, one servo method each, named by `evaluation.methods`.

A method file is a `_target_` node: the factory that builds the method (called with a
`mts.control.methods.MethodContext` and the file's other keys), optionally a `prepare` callable
(dotted path) run once in the main process before any trial, whose result the context carries, its `name` and `label` (the
method's column value and its legend text), the running-mean window of its stop rule and any
keys of its own. A learned method also has `checkpoint` (a trained .ckpt of its own, or null)
and `recipe` (`run`: trained by this run's dataset, model and train settings, cached; or null).
Interpolations such as `${controller.grad_window}` resolve against the run's config.

The files are looked up on Hydra's config search path, so a user's `--config-dir` can add
methods without any edit inside `mts`; a name found twice is refused (Hydra would take the
shipped file). The nodes are resolved here, read-only: the run records them as they ran in
`methods.yaml`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, fields, is_dataclass, replace
from pathlib import Path
from typing import Any

import yaml
from omegaconf import OmegaConf, open_dict
from omegaconf.errors import OmegaConfBaseException

from mts.config.checks import ConfigError, importable, require
from mts.config.factory_keys import check_factory_keys
from mts.config.learning import MAX_JITTER_PX

GROUP = "method"
RECIPES = ("run",)  # what trains a learned method without a checkpoint of its own
COMMON_KEYS = ("_target_", "name", "label", "grad_window")
# The groups whose keys a learned method's file may change for its recipe alone (its own model key).
RECIPE_GROUPS = ("model", "train")
# Its train group may give the jitter as an angle of the camera's field of view instead of in input
# pixels, so that the recipe moves the view by the same angle at every input size:
# train.jitter_px = round(jitter_deg / camera.fov_deg * model.input_size).
JITTER_ANGLE_KEY = "jitter_deg"


@dataclass(frozen=True)
class MethodSpec:
    """One resolved method file."""

    name: str
    label: str
    grad_window: int
    node: dict[str, Any]  # the whole resolved node, `_target_` included
    file: str  # where it was found

    @property
    def learned(self) -> bool:
        return "checkpoint" in self.node or "recipe" in self.node

    @property
    def checkpoint(self) -> str | None:
        return self.node.get("checkpoint")

    @property
    def recipe(self) -> str | None:
        return self.node.get("recipe")

    @property
    def prepare(self) -> str | None:
        """A callable (dotted path) run once before any trial, its result handed to the factory."""
        return self.node.get("prepare")

    @property
    def read_prepared(self) -> str | None:
        """A callable (dotted path) that reads the `prepare` result back from the run folder, where
        the run wrote it with the result's `write(path)`: how trial workers get it."""
        return self.node.get("read_prepared")

    def own_keys(self) -> dict[str, Any]:
        """The keys the factory receives besides the context (the recipe's groups are for its training)."""
        return {k: v for k, v in self.node.items() if k not in ("_target_", "prepare", "read_prepared", *RECIPE_GROUPS)}


def available_methods(folders: list[Path]) -> list[str]:
    return sorted({p.stem for folder in folders for p in (folder / GROUP).glob("*.yaml")})


def _find(name: str, folders: list[Path], listed_in: str = "evaluation.methods") -> Path:
    """The one file method/<name>.yaml on the search path. Hydra puts the shipped configs before a
    `--config-dir`, so a user's file of a shipped method's name would silently lose: refused."""
    found: dict[Path, Path] = {}  # real path -> the path as the search path names it (one entry per file)
    for candidate in (folder / GROUP / f"{name}.yaml" for folder in folders):
        if candidate.is_file():
            found.setdefault(candidate.resolve(), candidate)
    if len(found) > 1:
        raise ConfigError(f"{listed_in}={name!r} is ambiguous: method/{name}.yaml is in "
                          f"{' and '.join(str(c.parent.parent) for c in found.values())}; give your copy a name "
                          "of its own (its `name` key too)")
    if found:
        return next(iter(found.values()))
    raise ConfigError(f"{listed_in}={name!r} is invalid: no such method file method/{name}.yaml; "
                      f"available: {', '.join(available_methods(folders))}")


def _resolve(node: Any, run_config: Any, where: str) -> dict[str, Any]:
    """The node with its interpolations resolved against the run's config (not changed)."""
    base = OmegaConf.structured(run_config) if is_dataclass(run_config) else OmegaConf.create(run_config)
    base = OmegaConf.create(OmegaConf.to_container(base))  # a plain copy, so the key can be added
    try:
        with open_dict(base):
            base["_method_"] = node
        resolved = OmegaConf.to_container(base["_method_"], resolve=True)
    except OmegaConfBaseException as err:
        raise ConfigError(f"{where}: {str(getattr(err, 'msg', err)).splitlines()[0]}") from None
    return resolved


def read_method(name: str, folders: list[Path], run_config: Any, listed_in: str = "evaluation.methods") -> MethodSpec:
    path = _find(name, folders, listed_in)
    try:
        node = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        raise ConfigError(f"method file {path}: not a readable YAML mapping ({type(err).__name__})") from None
    require(isinstance(node, dict), f"method file {path}", type(node).__name__, "must be a mapping")
    for key in COMMON_KEYS:
        require(key in node, f"method file {path}", sorted(node), f"must have the key {key}")
    spec_node = _resolve(node, run_config, f"method file {path}")
    key = f"method.{name}"
    require("file" not in spec_node, f"{key}.file", spec_node.get("file"),
            "is reserved: methods.yaml records the method file's path under it; name the key otherwise")
    require(spec_node["name"] == name, f"{key}.name", spec_node["name"], f"must be the file's name, {name}")
    require(isinstance(spec_node["label"], str) and spec_node["label"] != "", f"{key}.label", spec_node["label"],
            "must be a non-empty string")
    window = spec_node["grad_window"]
    require(isinstance(window, int) and not isinstance(window, bool) and window >= 1, f"{key}.grad_window", window,
            "must be an integer >= 1")
    spec = MethodSpec(spec_node["name"], spec_node["label"], window, spec_node, str(path))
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
    check_factory_keys(spec_node["_target_"], spec.own_keys(), key)  # a misspelt factory or key fails now
    hooks = {hook: importable(spec_node[hook], f"{key}.{hook}")  # as does a misspelt hook, not after a training
             for hook in ("prepare", "read_prepared") if spec_node.get(hook) is not None}
    check = getattr(hooks.get("prepare"), "check", None)
    if callable(check):  # a prepare hook's own checks of the file, before any work (ensemble_for's seeds)
        check(run_config, spec)
    return spec


def recipe_changes(spec_node: dict[str, Any], run_config: Any, key: str) -> dict[str, dict[str, Any]]:
    """The run-config keys a learned method's file changes for its recipe, by group, each checked
    against its group's range: its `model` and `train` mappings, with a `train.jitter_deg` turned
    into the `train.jitter_px` it gives at the run's camera.fov_deg and the recipe's input size
    (7.5 deg: 16 px at 128 px, 28 at 224)."""
    changes = {}
    for group in RECIPE_GROUPS:
        value = spec_node.get(group)
        require(value is None or isinstance(value, dict), f"{key}.{group}", value, f"must be a mapping of {group} keys")
        changes[group] = dict(value or {})
    _check_recipe_keys(changes["model"], run_config, "model", f"{key}.model")  # the input size is sound
    train = changes["train"]
    if JITTER_ANGLE_KEY in train:
        where = f"{key}.train.{JITTER_ANGLE_KEY}"
        require("jitter_px" not in train, where, train[JITTER_ANGLE_KEY], "replaces train.jitter_px: set one of the two")
        train["jitter_px"] = _jitter_px(train.pop(JITTER_ANGLE_KEY), changes["model"], run_config, where)
    _check_recipe_keys(train, run_config, "train", f"{key}.train")
    return {group: keys for group, keys in changes.items() if keys}


def _jitter_px(deg: Any, model: dict[str, Any], run_config: Any, where: str) -> int:
    """train.jitter_px for a jitter of `deg` degrees at the recipe's input size (the file's `model`)."""
    fov = run_config.camera.fov_deg
    input_size = model.get("input_size", run_config.model.input_size)
    highest = min(fov / 2, MAX_JITTER_PX * fov / input_size)  # half the view, and train.jitter_px's range
    require(isinstance(deg, (int, float)) and not isinstance(deg, bool) and 0 <= deg <= highest, where, deg,
            f"must be a number of degrees in [0, {highest:.4g}] (half of camera.fov_deg, and at most "
            f"{MAX_JITTER_PX} px at model.input_size {input_size})")
    return round(deg / fov * input_size)


def _check_recipe_keys(changes: dict[str, Any], run_config: Any, group: str, key: str) -> None:
    """A learned method's `model` or `train` keys: keys of that group its recipe trains with, in
    their ranges."""
    known = [f.name for f in fields(getattr(run_config, group))] + ([JITTER_ANGLE_KEY] if group == "train" else [])
    unknown = sorted(set(changes) - set(known))
    require(not unknown, key, sorted(changes), f"unknown {group} key(s) {', '.join(unknown)}; known: {', '.join(known)}")
    replace(getattr(run_config, group), **changes).check(key)


def load_methods(run_config: Any, folders: list[Path], key: str = "evaluation.methods") -> list[MethodSpec]:
    """The methods the run's `key` names (a list, or one name: the baseline runs
    evaluation.reference alone) as resolved method files, in the order given, with the checks
    that span them: no method twice, the reference among them, every learned method with a model."""
    evaluation = run_config.evaluation
    value = functools.reduce(getattr, key.split("."), run_config)
    names, reference = [value] if isinstance(value, str) else list(value), evaluation.reference
    require(len(names) >= 1, key, names, "must name at least one method")
    twice = sorted({n for n in names if names.count(n) > 1})
    require(not twice, key, names, f"must name each method once ({', '.join(twice)} twice)")
    require(reference in names, "evaluation.reference", reference, f"must be one of {key} ({', '.join(names)})")
    specs = [read_method(name, folders, run_config, key) for name in names]
    for spec in specs:
        if spec.learned:
            require(spec.checkpoint is not None or spec.recipe is not None or evaluation.checkpoint is not None,
                    f"method.{spec.name}", "checkpoint: null, recipe: null",
                    "a learned method needs a checkpoint or a recipe (or evaluation.checkpoint)")
    return specs


def methods_record(specs: list[MethodSpec], reference: str, checkpoints: dict[str, Path] | None = None) -> str:
    """`methods.yaml` of a run: the methods as they ran, in order, the reference and, where given,
    each learned method's checkpoint as the run resolved it."""
    record: dict[str, Any] = {"reference": reference, "methods": [{"file": s.file, **s.node} for s in specs]}
    if checkpoints is not None:
        record["checkpoints"] = {name: str(path) for name, path in checkpoints.items()}
    return yaml.safe_dump(record, sort_keys=False)


def read_methods_record(text: str, where: str) -> tuple[list[MethodSpec], str, dict[str, Path]]:
    """(the specs, the reference, the checkpoints) of a `methods.yaml`, or a one-line error."""
    try:
        record = yaml.safe_load(text)
        specs = [MethodSpec(m["name"], m["label"], m["grad_window"], {k: v for k, v in m.items() if k != "file"},
                            m["file"]) for m in record["methods"]]
        return specs, record["reference"], {n: Path(p) for n, p in (record.get("checkpoints") or {}).items()}
    except (yaml.YAMLError, TypeError, KeyError) as err:
        raise ConfigError(f"{where}: not a methods record ({type(err).__name__}: {err})") from None
