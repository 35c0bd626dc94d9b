"""Where ImageNet ResNet18 weights come from: never the network, only local files (no torch here,
so the config check can look before anything heavy is imported)."""

from __future__ import annotations

import logging
import os
from pathlib import Path

from mts.core.cache import file_digest

log = logging.getLogger(__name__)

# torchvision's ResNet18_Weights.IMAGENET1K_V1 file, as the torch hub cache names it.
RESNET18_FILE = "resnet18-f37072fd.pth"
RESNET18_SHA256_PREFIX = "f37072fd"  # torch hub names a file by the first digits of its SHA-256


def torch_hub_dir() -> Path:
    """torch.hub.get_dir() without importing torch: $TORCH_HOME/hub, else $XDG_CACHE_HOME/torch/hub."""
    home = os.getenv("TORCH_HOME", os.path.join(os.getenv("XDG_CACHE_HOME", "~/.cache"), "torch"))
    return Path(home).expanduser() / "hub"


def candidate_paths(weights_path: str | None) -> list[Path]:
    if weights_path:
        return [Path(weights_path).expanduser()]
    return [torch_hub_dir() / "checkpoints" / RESNET18_FILE]


def find_weights(mode: str, weights_path: str | None) -> Path | None:
    """The weight file to use, or None for random initialisation. mode: auto | true | false."""
    if mode == "false":
        return None
    for path in candidate_paths(weights_path):
        if path.is_file():
            return path
    if mode == "true":  # also checked at config validation, so this is a guard
        raise FileNotFoundError(missing_weights_message(weights_path))
    log.warning("no ImageNet ResNet18 weights at %s: training from random initialisation "
                "(put %s there or set model.weights_path to use them)",
                ", ".join(map(str, candidate_paths(weights_path))), RESNET18_FILE)
    return None


def weights_identity(path: Path) -> str:
    """What a model's key says of its ImageNet weights: torchvision's file by its name (which
    carries the first digits of its SHA-256, checked here), any other file by its SHA-256, so
    that another file under a used name never reuses a model trained from the first."""
    digest = file_digest(path)
    if path.name == RESNET18_FILE and digest.startswith(RESNET18_SHA256_PREFIX):
        return path.name  # as the key has named it since weights were keyed
    return f"sha256:{digest}"


def missing_weights_message(weights_path: str | None) -> str:
    where = ", ".join(map(str, candidate_paths(weights_path)))
    return f"no ImageNet ResNet18 weights found at {where}; put {RESNET18_FILE} there or set model.weights_path"
