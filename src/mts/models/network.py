"""Deep-3DMTS network: a torchvision ResNet18 whose last layer regresses the 3DMTS gradient."""

from __future__ import annotations

import torch
from torch import nn
from torchvision.models import resnet18


IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


class GradientRegressor(nn.Module):
    """ResNet18 with fc replaced by Linear(512, n_outputs): (grad_x, grad_y, grad_z) by default."""

    def __init__(self, n_outputs: int = 3) -> None:
        super().__init__()
        self.backbone = resnet18(weights=None)
        self.backbone.fc = nn.Linear(self.backbone.fc.in_features, n_outputs)

    def load_imagenet(self, state_dict: dict[str, torch.Tensor]) -> None:
        """Load ImageNet weights into every layer but the new head. A state dict of another
        network raises ValueError before any tensor is copied: a part-loaded network would train
        as a mix of the two."""
        if not isinstance(state_dict, dict):
            raise ValueError(f"a {type(state_dict).__name__}, not a state dict")
        state = {k: v for k, v in state_dict.items() if not k.startswith("fc.")}
        own = {k: v for k, v in self.backbone.state_dict().items() if not k.startswith("fc.")}
        # BatchNorm fills in a missing num_batches_tracked itself (older torchvision files lack it).
        missing = sorted(k for k in own.keys() - state.keys() if not k.endswith("num_batches_tracked"))
        unexpected = sorted(state.keys() - own.keys())
        reshaped = sorted(k for k in own.keys() & state.keys() if getattr(state[k], "shape", None) != own[k].shape)
        if missing or unexpected or reshaped:
            raise ValueError(f"{len(missing)} tensor(s) missing, {len(unexpected)} unexpected, {len(reshaped)} "
                             f"of another shape, e.g. {(reshaped + unexpected + missing)[0]}")
        self.backbone.load_state_dict(state, strict=False)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return self.backbone(images)

    def features(self, images: torch.Tensor) -> torch.Tensor:
        """The 512 values the head reads (torchvision's forward up to the flattened pool), so that
        `self.backbone.fc(self.features(x))` is the forward, operation for operation."""
        b = self.backbone
        x = b.maxpool(b.relu(b.bn1(b.conv1(images))))
        x = b.layer4(b.layer3(b.layer2(b.layer1(x))))
        return torch.flatten(b.avgpool(x), 1)


def normalise(images_uint8: torch.Tensor) -> torch.Tensor:
    """uint8 (N, 3, H, W) -> float, ImageNet mean/std normalised (the training preprocessing)."""
    mean = torch.tensor(IMAGENET_MEAN, device=images_uint8.device).view(1, 3, 1, 1)
    std = torch.tensor(IMAGENET_STD, device=images_uint8.device).view(1, 3, 1, 1)
    return (images_uint8.float() / 255.0 - mean) / std
