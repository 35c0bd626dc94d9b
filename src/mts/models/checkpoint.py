"""Loading a trained regressor back from a Lightning checkpoint, with the config it was trained on,
and the ImageNet weights a training starts from.

Checkpoints are data: they are read with `weights_only=True`, which never runs pickled code, and
anything that is not a checkpoint of this network is refused in one line.
"""

from __future__ import annotations

from pathlib import Path

import torch

from mts.core.errors import UserError
from mts.core.weights_files import RESNET18_FILE
from mts.models.network import GradientRegressor


def load_regressor(path: Path) -> tuple[GradientRegressor, dict]:
    """(network in eval mode, run config stored at training time: model, train, precision...)."""
    try:
        checkpoint = torch.load(path, map_location="cpu", weights_only=True)
        run_config = checkpoint["hyper_parameters"]["run_config"]
        net = GradientRegressor(run_config["model"]["n_outputs"])
        state = {k.removeprefix("net."): v for k, v in checkpoint["state_dict"].items() if k.startswith("net.")}
        net.load_state_dict(state)
    except Exception as err:  # noqa: BLE001 - whatever a foreign (or unreadable) file makes torch raise
        raise UserError(f"{path} is not a Deep-3DMTS checkpoint this version can load ({_reason(err)})") from None
    return net.eval(), run_config


def load_imagenet_weights(net: GradientRegressor, path: Path) -> None:
    """torchvision's ImageNet ResNet18 weights into every layer but the head, or one line if the
    file is not those weights."""
    try:
        net.load_imagenet(torch.load(path, map_location="cpu", weights_only=True))
    except Exception as err:  # noqa: BLE001 - as above
        raise UserError(f"{path} is not torchvision's ResNet18 ImageNet weights ({_reason(err)}): "
                        f"replace it, or point model.weights_path at {RESNET18_FILE}") from None


def _reason(err: Exception) -> str:
    """The first line of what a foreign file made torch raise, short enough for one line."""
    text = str(err).strip()
    return text.splitlines()[0][:200] if text else type(err).__name__
