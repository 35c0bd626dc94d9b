"""The dataset folder as a LightningDataModule: PNGs decoded and normalised once, kept in memory."""

from __future__ import annotations

from pathlib import Path

import cv2
import lightning as L
import numpy as np
import pandas as pd
import torch
from torch.utils.data import DataLoader, Dataset

from mts.models.network import normalise

TARGETS = ("grad_x", "grad_y", "grad_z")


def load_images(dataset_dir: Path, relative_paths: list[str], size: int) -> torch.Tensor:
    """uint8 tensor (N, 3, size, size): decoded, RGB, resized once with area interpolation."""
    out = np.empty((len(relative_paths), size, size, 3), np.uint8)
    for i, rel in enumerate(relative_paths):
        bgr = cv2.imread(str(dataset_dir / rel), cv2.IMREAD_COLOR)
        if bgr is None:
            raise FileNotFoundError(f"cannot read image {dataset_dir / rel}")
        out[i] = cv2.resize(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), (size, size), interpolation=cv2.INTER_AREA)
    return torch.from_numpy(out).permute(0, 3, 1, 2).contiguous()


def normalised_channels_last(images_uint8: torch.Tensor, chunk: int = 64) -> torch.Tensor:
    """float32 (N, 3, H, W) in channels-last memory, ImageNet-normalised, chunk by chunk.

    Normalising once here instead of per batch saves a few passes over every batch (batching
    became about 5x faster on two cores) and gives the same values: the normalisation is
    elementwise, and the jitter shift is a copy, so the two commute exactly.
    """
    out = torch.empty(images_uint8.shape, dtype=torch.float32, memory_format=torch.channels_last)
    for start in range(0, len(images_uint8), chunk):
        out[start:start + chunk] = normalise(images_uint8[start:start + chunk])
    return out


def shift_images(images: torch.Tensor, dx: torch.Tensor, dy: torch.Tensor) -> torch.Tensor:
    """Translate each image by whole pixels, repeating the border (random translation jitter)."""
    pad = int(max(dx.abs().max(), dy.abs().max()))
    if pad == 0:
        return images
    padded = torch.nn.functional.pad(images.float(), (pad, pad, pad, pad), mode="replicate").to(images.dtype)
    h, w = images.shape[-2:]
    return torch.stack([padded[i, :, pad - y: pad - y + h, pad - x: pad - x + w]
                        for i, (x, y) in enumerate(zip(dx.tolist(), dy.tolist()))])


class GradientImages(Dataset):
    """(normalised image, gradient target) pairs from in-memory normalised images."""

    def __init__(self, images: torch.Tensor, targets: torch.Tensor) -> None:
        self.images, self.targets = images, targets

    def __len__(self) -> int:
        return len(self.targets)

    def __getitem__(self, index: int) -> tuple[torch.Tensor, torch.Tensor]:
        return self.images[index], self.targets[index]


class JitterCollate:
    """Batches normalised images and shifts them at random by up to `jitter_px` pixels."""

    def __init__(self, jitter_px: int, generator: torch.Generator | None) -> None:
        self.jitter_px, self.generator = jitter_px, generator

    def __call__(self, batch):
        # Stacking the images' channels-last (H, W, 3) views gives a channels-last batch in one copy.
        images = torch.stack([b[0].permute(1, 2, 0) for b in batch]).permute(0, 3, 1, 2)
        targets = torch.stack([b[1] for b in batch])
        if self.jitter_px > 0:
            shape = (len(batch),)
            dx = torch.randint(-self.jitter_px, self.jitter_px + 1, shape, generator=self.generator)
            dy = torch.randint(-self.jitter_px, self.jitter_px + 1, shape, generator=self.generator)
            images = shift_images(images, dx, dy)
        return images.contiguous(memory_format=torch.channels_last), targets


class GradientDataModule(L.LightningDataModule):
    def __init__(self, dataset_dir: Path, batch_size: int, image_size: int = 224, jitter_px: int = 0,
                 seed: int = 0, n_outputs: int = 3) -> None:
        super().__init__()
        self.dataset_dir = Path(dataset_dir)
        self.batch_size, self.image_size, self.jitter_px, self.seed = batch_size, image_size, jitter_px, seed
        self.targets = TARGETS[:n_outputs]
        self.train_set: GradientImages | None = None
        self.val_set: GradientImages | None = None

    def setup(self, stage: str | None = None) -> None:
        if self.train_set is not None:
            return
        samples = pd.read_csv(self.dataset_dir / "samples.csv")
        for split in ("train", "val"):
            rows = samples[samples.split == split]
            images = normalised_channels_last(load_images(self.dataset_dir, rows.image.tolist(), self.image_size))
            targets = torch.tensor(rows[list(self.targets)].to_numpy(), dtype=torch.float32)
            setattr(self, f"{split}_set", GradientImages(images, targets))

    def train_dataloader(self) -> DataLoader:
        generator = torch.Generator().manual_seed(self.seed)
        return DataLoader(self.train_set, batch_size=self.batch_size, shuffle=True, generator=generator,
                          collate_fn=JitterCollate(self.jitter_px, torch.Generator().manual_seed(self.seed + 1)))

    def val_dataloader(self) -> DataLoader:
        return DataLoader(self.val_set, batch_size=self.batch_size, shuffle=False,
                          collate_fn=JitterCollate(0, None))
