"""dataset.json read as data: what a dataset folder says of itself (its fingerprint, the scene
seeds it was drawn from, the config it was made with), checked field by field, since a
train.dataset_dir may be anybody's folder. Light on purpose: the training process reads it too."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from mts.core.checks import ConfigError, in_range, integers, one_name, require
from mts.config.world import FOV_DEG_RANGE
from mts.core.errors import UserError


def read_dataset_meta(dataset_dir: Path) -> dict:
    """dataset.json of a dataset folder, or one line naming the field that is not what this
    project writes (the folder is then not a dataset training can use)."""
    try:
        meta = json.loads((dataset_dir / "dataset.json").read_text())
    except (OSError, ValueError) as err:
        raise UserError(f"{dataset_dir} is not a dataset folder (dataset.json: {err.__class__.__name__})") from None
    try:
        _check_fields(meta)
    except ConfigError as err:
        raise UserError(f"{dataset_dir}: dataset.json's {err} (not a dataset this project wrote)") from None
    return meta


def targets_made_with(meta: dict, fov_deg: float, orientation_gain: float) -> tuple[float, float]:
    """(camera.fov_deg, controller.orientation_gain) the dataset's orientation targets were made
    with; a dataset that does not record one was made with the values it is given here."""
    made_with = meta.get("config", {})
    return (made_with.get("camera", {}).get("fov_deg", fov_deg),
            made_with.get("controller", {}).get("orientation_gain", orientation_gain))


def _check_fields(meta: Any) -> None:
    require(isinstance(meta, dict), "content", type(meta).__name__, "must be a JSON object")
    one_name(meta.get("fingerprint"), "fingerprint")  # part of the model key, and of the cache paths read by it
    integers(meta.get("scene_seeds"), "scene_seeds")  # the evaluation refuses trials on them
    made_with = meta.get("config", {})
    require(isinstance(made_with, dict), "config", made_with, "must be a JSON object")
    for group in ("camera", "controller"):
        require(isinstance(made_with.get(group, {}), dict), f"config.{group}", made_with.get(group),
                "must be a JSON object")
    # A value it does not record is the run's (targets_made_with), checked with the run's config.
    camera, controller = made_with.get("camera", {}), made_with.get("controller", {})
    if "fov_deg" in camera:
        in_range(camera["fov_deg"], FOV_DEG_RANGE, "config.camera.fov_deg")
    if "orientation_gain" in controller:
        in_range(controller["orientation_gain"], (0, 1), "config.controller.orientation_gain")


def training_data(meta: dict, n_train: int, n_val: int) -> dict:
    """What a model records of the data it was trained on (its checkpoint's run config, its
    metrics.json and each series' settings.json): the reports name it beside the losses, which
    are on these samples."""
    made_with = meta.get("config", {}).get("dataset", {})
    return {"trajectories": meta.get("n_trajectories"), "train": n_train, "val": n_val,
            "beyond_best_view": list(made_with.get("beyond_best_view") or [])}
