"""Deep-3DMTS network: a torchvision ResNet18 whose last layer regresses the 3DMTS gradient."""

from __future__ import annotations

import torch
from torch import nn
from torchvision.models import resnet18

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


# A float and the signed integer of its width order the same way for every value >= +0, and
# every negative float (sign bit set) is a negative integer: relu(x) == max(bits(x), 0).
_SAME_WIDTH_INT = {torch.bfloat16: torch.int16, torch.float16: torch.int16,
                   torch.float32: torch.int32, torch.float64: torch.int64}


def relu_on_bits_(x: torch.Tensor) -> torch.Tensor:
    """In-place ReLU computed on the bit pattern (x's storage viewed as signed integers).

    ATen's bf16 ReLU converts each element to float32 and back and runs at about a fifth of
    memory speed on the CPU; the integer clamp needs no conversion. The values are those of
    torch.relu_ except that -0.0 and negative NaNs become +0.0 (torch keeps them), which
    changes no nonzero value downstream.
    """
    int_dtype = _SAME_WIDTH_INT.get(x.dtype)
    if int_dtype is None:
        return x.relu_()
    x.view(int_dtype).clamp_min_(0)
    return x


class _ReLUOnBits(torch.autograd.Function):
    """In-place ReLU on the bits, with ReLU's own backward (grad where the output is > 0)."""

    @staticmethod
    def forward(ctx, x: torch.Tensor) -> torch.Tensor:
        relu_on_bits_(x)
        ctx.mark_dirty(x)
        ctx.save_for_backward(x)
        return x

    @staticmethod
    def backward(ctx, grad: torch.Tensor) -> torch.Tensor:
        (out,) = ctx.saved_tensors
        return torch.ops.aten.threshold_backward(grad, out, 0)


class ReLUOnBits(nn.Module):
    """Drop-in for torchvision's `nn.ReLU(inplace=True)`: same outputs and gradients, faster in bf16."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if torch.is_grad_enabled() and x.requires_grad:
            return _ReLUOnBits.apply(x)
        return relu_on_bits_(x)


class GradientRegressor(nn.Module):
    """ResNet18 with fc replaced by Linear(512, n_outputs): (grad_x, grad_y, grad_z) by default.
    Its ReLUs compute on the bits (`ReLUOnBits`); the weights are torchvision's, unchanged."""

    def __init__(self, n_outputs: int = 3) -> None:
        super().__init__()
        self.backbone = resnet18(weights=None)
        self.backbone.fc = nn.Linear(self.backbone.fc.in_features, n_outputs)
        for parent in self.backbone.modules():
            for name, child in parent.named_children():
                if isinstance(child, nn.ReLU):
                    setattr(parent, name, ReLUOnBits())

    def load_imagenet(self, state_dict: dict[str, torch.Tensor]) -> None:
        """Load ImageNet weights into every layer but the new head."""
        state = {k: v for k, v in state_dict.items() if not k.startswith("fc.")}
        missing, unexpected = self.backbone.load_state_dict(state, strict=False)
        assert set(missing) == {"fc.weight", "fc.bias"} and not unexpected, (missing, unexpected)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return self.backbone(images)


def normalise(images_uint8: torch.Tensor) -> torch.Tensor:
    """uint8 (N, 3, H, W) -> float, ImageNet mean/std normalised (the training preprocessing)."""
    mean = torch.tensor(IMAGENET_MEAN, device=images_uint8.device).view(1, 3, 1, 1)
    std = torch.tensor(IMAGENET_STD, device=images_uint8.device).view(1, 3, 1, 1)
    return (images_uint8.float() / 255.0 - mean) / std
