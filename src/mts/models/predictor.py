"""Deep-3DMTS inference: an RGB image in, the network's outputs out (the predicted 3DMTS gradient,
and for a 6-output model the orientation correction and the fruit size too)."""

from __future__ import annotations

import time
from contextlib import contextmanager
from pathlib import Path

import cv2
import numpy as np
import torch

from mts.core.errors import UserError
from mts.models.checkpoint import load_regressor
from mts.models.targets import TARGET_SCALES, TARGETS
from mts.models.network import normalise


def precast_for_autocast(net: torch.nn.Module, dtype: torch.dtype) -> None:
    """Store the convolution and linear parameters in `dtype`, the type autocast casts them to.

    Autocast casts every fp32 weight again on every call (its cache lives only as long as one
    `with autocast` block), which cost about 7 ms of a 15 ms forward at 128 px in one thread
    (10 of 23 ms at 224 px). The cast is deterministic rounding, so doing it once gives the same
    outputs bit for bit (tested); batch norm, which autocast leaves in fp32, keeps its parameters.
    """
    for module in net.modules():
        if isinstance(module, (torch.nn.Conv2d, torch.nn.Linear)):
            for name, param in module.named_parameters(recurse=False):
                setattr(module, name, torch.nn.Parameter(param.detach().to(dtype), requires_grad=False))


# The servo's CNN forward always runs on this many intra-op threads. An fp32 convolution's
# last bits depend on how its reductions are split between threads (on a CPU without bf16
# units, 1 and 2 threads differed by an ulp in the gradient), so a forward that took the
# process's thread count would make a trajectory depend on how many trial workers shared the
# cores. One thread is what each worker of the default evaluation uses anyway.
INFERENCE_THREADS = 1


@contextmanager
def intra_op_threads(n: int):
    """torch's intra-op thread count set to `n` for the block, and restored after it."""
    before = torch.get_num_threads()
    if before != n:
        torch.set_num_threads(n)
    try:
        yield
    finally:
        if before != n:
            torch.set_num_threads(before)


class CnnPredictor:
    """Wraps a trained checkpoint; preprocessing is the training one (area resize, ImageNet norm)."""

    def __init__(self, checkpoint: Path, device: str = "cpu", n_outputs: int = 3) -> None:
        self.net, self.run_config = load_regressor(checkpoint)
        found = self.run_config["model"]["n_outputs"]
        if found != n_outputs:
            raise UserError(f"{checkpoint} regresses {found} value(s); this method needs the {n_outputs} of "
                            f"({', '.join(TARGETS[:n_outputs])})")
        self.scales = np.array(TARGET_SCALES[:n_outputs])
        self.device = torch.device(device)
        self.net = self.net.to(self.device, memory_format=torch.channels_last)
        self.input_size = self.run_config["model"]["input_size"]
        self.autocast = self.run_config["precision"].startswith("bf16")
        if self.autocast:
            precast_for_autocast(self.net, torch.bfloat16)

    def _batch(self, rgb: np.ndarray) -> torch.Tensor:
        resized = cv2.resize(rgb, (self.input_size, self.input_size), interpolation=cv2.INTER_AREA)
        batch = torch.from_numpy(resized).permute(2, 0, 1).unsqueeze(0).to(self.device)
        return normalise(batch).contiguous(memory_format=torch.channels_last)

    def _forward(self, compute):
        with torch.inference_mode(), intra_op_threads(INFERENCE_THREADS), \
                torch.autocast(self.device.type, dtype=torch.bfloat16, enabled=self.autocast):
            return compute()

    def _outputs(self, raw: torch.Tensor) -> np.ndarray:
        return raw.float()[0].cpu().numpy().astype(np.float64) / self.scales

    def __call__(self, rgb: np.ndarray) -> tuple[np.ndarray, dict[str, float]]:
        t0 = time.perf_counter()
        batch = self._batch(rgb)
        t1 = time.perf_counter()
        out = self._outputs(self._forward(lambda: self.net(batch)))
        t2 = time.perf_counter()
        return out, {"preprocess": t1 - t0, "forward": t2 - t1}

    def with_features(self, rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
        """The outputs and the 512 features the head read (the same forward, split before the head)."""
        t0 = time.perf_counter()
        batch = self._batch(rgb)
        t1 = time.perf_counter()

        def split():
            features = self.net.features(batch)
            return self.net.backbone.fc(features), features

        raw, features = self._forward(split)
        out = self._outputs(raw)
        t2 = time.perf_counter()
        return out, features.float()[0].cpu().numpy().astype(np.float64), {"preprocess": t1 - t0, "forward": t2 - t1}
