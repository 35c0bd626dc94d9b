"""Loading a trained regressor back from a Lightning checkpoint, with the config it was trained on,
and the ImageNet weights a training starts from.

Checkpoints are data: they are read with `weights_only=True`, which never runs pickled code, and
anything that is not a checkpoint of this network is refused in one line.
"""

from __future__ import annotations

from pathlib import Path

import torch

from mts.core.checks import in_range, integers, one_name, require
from mts.config.learning import INPUT_SIZE_RANGE, N_OUTPUTS_RANGE, PRECISIONS
from mts.core.errors import UserError, one_line
from mts.core.weights_files import RESNET18_FILE
from mts.models.network import GradientRegressor


def load_regressor(path: Path) -> tuple[GradientRegressor, dict]:
    """(network in eval mode, run config stored at training time: model, train, precision...)."""
    try:
        checkpoint = torch.load(path, map_location="cpu", weights_only=True)
        run_config = checkpoint["hyper_parameters"]["run_config"]
        _check_run_config(run_config)
        net = GradientRegressor(run_config["model"]["n_outputs"])
        state = {k.removeprefix("net."): v for k, v in checkpoint["state_dict"].items() if k.startswith("net.")}
        net.load_state_dict(state)
    except Exception as err:  # noqa: BLE001 - whatever a foreign (or unreadable) file makes torch raise
        raise UserError(f"{path} is not a Deep-3DMTS checkpoint this version can load ({_reason(err)})") from None
    return net.eval(), run_config


def _check_run_config(run_config: dict) -> None:
    """The fields of the stored run config that the servo, the seed check and the reports read,
    in the ranges a run's config has (a ConfigError, and so a ValueError, names the field)."""
    in_range(run_config["model"]["n_outputs"], N_OUTPUTS_RANGE, "model.n_outputs", integer=True)
    in_range(run_config["model"]["input_size"], INPUT_SIZE_RANGE, "model.input_size", integer=True)
    require(run_config["precision"] in PRECISIONS, "precision", run_config["precision"],
            f"must be {' or '.join(PRECISIONS)}")
    one_name(run_config["dataset_fingerprint"], "dataset_fingerprint")
    if "dataset_scene_seeds" in run_config:  # absent in older checkpoints: their dataset's are read
        integers(run_config["dataset_scene_seeds"], "dataset_scene_seeds")
    if "training_data" in run_config:  # absent in older checkpoints: the reports say it is not recorded
        data = run_config["training_data"]
        require(isinstance(data, dict), "training_data", data, "must be a JSON object")
        for key in ("train", "val"):
            in_range(data[key], (0, float("inf")), f"training_data.{key}", integer=True)
        if data["trajectories"] is not None:
            in_range(data["trajectories"], (0, float("inf")), "training_data.trajectories", integer=True)
        require(isinstance(data["beyond_best_view"], list)
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in data["beyond_best_view"]),
                "training_data.beyond_best_view", data["beyond_best_view"], "must be a list of offsets in metres")


def load_imagenet_weights(net: GradientRegressor, path: Path) -> None:
    """torchvision's ImageNet ResNet18 weights into every layer but the head, or one line if the
    file is not those weights."""
    try:
        net.load_imagenet(torch.load(path, map_location="cpu", weights_only=True))
    except Exception as err:  # noqa: BLE001 - as above
        raise UserError(f"{path} is not torchvision's ResNet18 ImageNet weights ({_reason(err)}): "
                        f"replace it, or point model.weights_path at {RESNET18_FILE}") from None


def _reason(err: Exception) -> str:
    """What a foreign file made torch or the checks raise, in a few words."""
    if isinstance(err, KeyError) and err.args:
        return f"it has no {err.args[0]!r}"
    return one_line(err)
