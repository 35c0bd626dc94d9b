"""Loading a trained regressor back from a Lightning checkpoint, with the config it was trained on."""

from __future__ import annotations

from pathlib import Path

import torch

from mts.models.network import GradientRegressor


def load_regressor(path: Path) -> tuple[GradientRegressor, dict]:
    """(network in eval mode, run config stored at training time: model, train, precision...)."""
    checkpoint = torch.load(path, map_location="cpu", weights_only=False)
    run_config = checkpoint["hyper_parameters"]["run_config"]
    net = GradientRegressor(run_config["model"]["n_outputs"])
    state = {k.removeprefix("net."): v for k, v in checkpoint["state_dict"].items() if k.startswith("net.")}
    net.load_state_dict(state)
    return net.eval(), run_config
