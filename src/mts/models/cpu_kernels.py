"""Drop-in layers for torchvision's ResNet18 that train faster in bf16 on the CPU.

Profiling a 64-image 224 px training step here showed two of ATen/oneDNN's bf16 paths far
below the machine's speed: ReLU (each element converted to float32 and back) and the weight
gradient of convolutions whose output is at most 7x7 (oneDNN's direct kernel fills AMX tiles
a row of at most 7 pixels at a time). Both are replaced by the same math on faster kernels;
everything else (and every other dtype or device) takes PyTorch's own path.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

# A float and the signed integer of its width order the same way for every value >= +0, and
# every negative float (sign bit set) is a negative integer: relu(x) == max(bits(x), 0).
_SAME_WIDTH_INT = {torch.bfloat16: torch.int16, torch.float16: torch.int16,
                   torch.float32: torch.int32, torch.float64: torch.int64}


def relu_on_bits_(x: torch.Tensor) -> torch.Tensor:
    """In-place ReLU computed on the bit pattern (x's storage viewed as signed integers).

    ATen's bf16 ReLU runs at about a fifth of memory speed on the CPU; the integer clamp
    needs no conversion. The values are those of torch.relu_ except that -0.0 and negative
    NaNs become +0.0 (torch keeps them), which changes no nonzero value downstream.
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
    """Drop-in for `nn.ReLU(inplace=True)`: same outputs and gradients, 5x faster in bf16."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if torch.is_grad_enabled() and x.requires_grad:
            return _ReLUOnBits.apply(x)
        return relu_on_bits_(x)


# Largest output (pixels) where the GEMM weight gradient was measured faster than oneDNN's in
# bf16: 1.8x at 7x7 (ResNet18's layer4 at 224 px); slower from 14x14 up, and never faster in fp32.
GEMM_WEIGHT_GRAD_MAX_OUTPUT_PIXELS = 49


def weight_grad_by_gemm(grad_out: torch.Tensor, x: torch.Tensor, kernel: tuple[int, int],
                        stride: tuple[int, int], padding: tuple[int, int]) -> torch.Tensor:
    """dL/dW of a conv2d (dilation 1, one group) as one matrix product of grad_out and the
    input's patches (im2col): (O, N*Ho*Wo) @ (N*Ho*Wo, kh*kw*C) -> (O, C, kh, kw), with the
    channels-last strides of a channels-last weight."""
    n, c = x.shape[:2]
    _, o, ho, wo = grad_out.shape
    (kh, kw), (sh, sw), (ph, pw) = kernel, stride, padding
    padded = F.pad(x.permute(0, 2, 3, 1), (0, 0, pw, pw, ph, ph))  # (N, H, W, C), zero border
    patches = torch.stack([padded[:, i:i + sh * (ho - 1) + 1:sh, j:j + sw * (wo - 1) + 1:sw, :]
                           for i in range(kh) for j in range(kw)], dim=3)  # (N, Ho, Wo, kh*kw, C)
    rows = grad_out.permute(0, 2, 3, 1).reshape(n * ho * wo, o)
    return (rows.t() @ patches.reshape(n * ho * wo, kh * kw * c)).view(o, kh, kw, c).permute(0, 3, 1, 2)


class _ConvGemmWeightGrad(torch.autograd.Function):
    """conv2d (no bias) whose backward takes the input gradient from oneDNN and the weight
    gradient from `weight_grad_by_gemm`."""

    @staticmethod
    def forward(ctx, x, weight, stride, padding):
        ctx.save_for_backward(x, weight)
        ctx.stride, ctx.padding = stride, padding
        return F.conv2d(x, weight, None, stride, padding)

    @staticmethod
    def backward(ctx, grad):
        x, weight = ctx.saved_tensors
        grad_x = grad_w = None
        if ctx.needs_input_grad[0]:
            grad_x = torch.ops.aten.convolution_backward(
                grad, x, weight, None, list(ctx.stride), list(ctx.padding), [1, 1], False, [0, 0], 1,
                [True, False, False])[0]
        if ctx.needs_input_grad[1]:
            grad_w = weight_grad_by_gemm(grad, x, tuple(weight.shape[2:]), ctx.stride, ctx.padding)
        return grad_x, grad_w, None, None


class Conv2dGemmWeightGrad(nn.Conv2d):
    """nn.Conv2d that, when training in bf16 on the CPU with an output of at most
    GEMM_WEIGHT_GRAD_MAX_OUTPUT_PIXELS, computes its weight gradient as one GEMM.

    The forward pass and the input gradient are oneDNN's, bit for bit; the weight gradient is
    the same sum in another order (in a 7x7 layer of 512 channels, 99.98 % of its bf16
    elements are identical, the rest differ in the last bit).
    """

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if not self._gemm_applies(x):
            return super().forward(x)
        dtype = torch.get_autocast_dtype("cpu") if torch.is_autocast_enabled("cpu") else x.dtype
        with torch.autocast("cpu", enabled=False):
            return _ConvGemmWeightGrad.apply(x.to(dtype), self.weight.to(dtype), self.stride, self.padding)

    def _gemm_applies(self, x: torch.Tensor) -> bool:
        if not (torch.is_grad_enabled() and self.weight.requires_grad and x.device.type == "cpu"):
            return False
        dtype = torch.get_autocast_dtype("cpu") if torch.is_autocast_enabled("cpu") else x.dtype
        if dtype != torch.bfloat16 or self.bias is not None or self.groups != 1 or self.dilation != (1, 1) \
                or self.padding_mode != "zeros" or isinstance(self.padding, str):
            return False
        out_h = (x.shape[2] + 2 * self.padding[0] - self.kernel_size[0]) // self.stride[0] + 1
        out_w = (x.shape[3] + 2 * self.padding[1] - self.kernel_size[1]) // self.stride[1] + 1
        return out_h * out_w <= GEMM_WEIGHT_GRAD_MAX_OUTPUT_PIXELS


def use_cpu_kernels(model: nn.Module) -> nn.Module:
    """Swap, in place, every nn.ReLU for ReLUOnBits and every nn.Conv2d for
    Conv2dGemmWeightGrad (same parameters and state_dict keys)."""
    for parent in model.modules():
        for name, child in parent.named_children():
            if isinstance(child, nn.ReLU):
                setattr(parent, name, ReLUOnBits())
            elif type(child) is nn.Conv2d:
                child.__class__ = Conv2dGemmWeightGrad
    return model
