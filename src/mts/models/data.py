"""The dataset folder as a LightningDataModule: PNGs decoded and normalised once, kept in memory."""

from __future__ import annotations

import functools
from pathlib import Path

import cv2
import lightning as L
import numpy as np
import pandas as pd
import torch
from torch.utils.data import DataLoader, Dataset, Sampler

from mts.core.errors import UserError
from mts.models.network import normalise
from mts.models.targets import TARGET_SCALES, TARGETS



def read_samples(path: Path, columns: tuple[str, ...]) -> pd.DataFrame:
    """samples.csv with the columns `columns` (split, image and the targets), or one line naming
    the column and the line that cannot be used (lines as this project writes the file: a header,
    then a sample per line)."""
    try:
        samples = pd.read_csv(path)
    except (OSError, ValueError) as err:
        raise UserError(f"cannot read {path}: {str(err).splitlines()[0]}") from None
    missing = [c for c in columns if c not in samples.columns]
    if missing:
        raise UserError(f"{path} lacks the column(s) {', '.join(missing)}")
    odd = sorted({str(split) for split in samples.split} - {"train", "val"})  # str: an empty cell is NaN
    if odd:
        raise UserError(f"{path}: split must be 'train' or 'val', found {odd}")
    empty = [split for split in ("train", "val") if not (samples.split == split).any()]
    if empty:
        raise UserError(f"{path} has no {' and no '.join(empty)} rows: it needs both splits")

    def refuse_first(column: str, bad: np.ndarray, rule: str) -> None:
        if bad.any():
            row = int(np.argmax(bad))
            found = samples[column].iloc[row]
            shown = "empty or NA" if pd.isna(found) else repr(str(found))
            raise UserError(f"{path}: {column} on line {row + 2} is {shown}, {rule}")

    for column in (c for c in columns if c not in ("split", "image")):
        values = pd.to_numeric(samples[column], errors="coerce")
        bool_column = pd.api.types.is_bool_dtype(values)  # True/False would train as 1 and 0
        refuse_first(column, np.full(len(values), bool_column) | ~np.isfinite(values.to_numpy(dtype=float)),
                     "not a finite number")
        samples[column] = values  # numbers read as text (an object column) become numbers; others keep their bits
    # An image outside the folder, by its path or through a link, would escape the folder's digest
    # and so the model key.
    folder = path.parent.resolve()
    refuse_first("image", np.array([not _inside(folder, rel) for rel in samples.image], dtype=bool),
                 "not a path inside the dataset folder")
    return samples


def _inside(folder: Path, rel) -> bool:
    """Whether `rel` names a path inside `folder` once links are followed."""
    try:
        return isinstance(rel, str) and (folder / rel).resolve().is_relative_to(folder)
    except (OSError, RuntimeError, ValueError):  # a link loop, a NUL byte
        return False


def load_images(dataset_dir: Path, relative_paths: list[str], size: int) -> torch.Tensor:
    """uint8 tensor (N, 3, size, size): decoded, RGB, resized once with area interpolation."""
    out = np.empty((len(relative_paths), size, size, 3), np.uint8)
    for i, rel in enumerate(relative_paths):
        bgr = cv2.imread(str(dataset_dir / rel), cv2.IMREAD_COLOR)
        if bgr is None:
            raise UserError(f"cannot read image {dataset_dir / rel}: missing or not an image")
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
    """(normalised image, gradient target, dx, dy) from in-memory normalised images. An item is an
    index, or (index, dx, dy) from `EpochShuffle`: the whole-pixel shift to apply to that image."""

    def __init__(self, images: torch.Tensor, targets: torch.Tensor) -> None:
        self.images, self.targets = images, targets

    def __len__(self) -> int:
        return len(self.targets)

    def __getitem__(self, item):
        index, dx, dy = item if isinstance(item, tuple) else (item, 0, 0)
        return self.images[index], self.targets[index], dx, dy


def epoch_seed(seed: int, epoch: int) -> int:
    """A well-mixed 63-bit seed for one epoch of a training seeded with `seed`."""
    return int(np.random.SeedSequence([seed, epoch]).generate_state(1, np.uint64)[0] >> np.uint64(1))


class EpochShuffle(Sampler):
    """The training order and jitter shifts of an epoch, drawn from (seed, epoch) alone.

    Lightning calls `set_epoch` before every epoch, a resumed training's first one included, so
    epoch k of a training that was interrupted and resumed sees the order and shifts of epoch k
    of an uninterrupted one (a generator seeded once per `fit` would restart at epoch 0's).
    """

    def __init__(self, n_items: int, seed: int, jitter_px: int) -> None:
        self.n_items, self.seed, self.jitter_px, self.epoch = n_items, seed, jitter_px, 0

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def __len__(self) -> int:
        return self.n_items

    def __iter__(self):
        generator = torch.Generator().manual_seed(epoch_seed(self.seed, self.epoch))
        order = torch.randperm(self.n_items, generator=generator).tolist()
        j = self.jitter_px
        shifts = (torch.randint(-j, j + 1, (self.n_items, 2), generator=generator).tolist() if j
                  else [(0, 0)] * self.n_items)
        return iter([(index, dx, dy) for index, (dx, dy) in zip(order, shifts)])


def collate_shifted(batch, response: tuple | None = None):
    """A channels-last batch (stacking the images' channels-last views is one copy), each image
    shifted by its own whole-pixel jitter; with `response` (targets.shift_response), the targets
    that follow the fruit's place in the image move with it."""
    images = torch.stack([b[0].permute(1, 2, 0) for b in batch]).permute(0, 3, 1, 2)
    targets = torch.stack([b[1] for b in batch])
    dx = torch.tensor([b[2] for b in batch])
    dy = torch.tensor([b[3] for b in batch])
    if dx.any() or dy.any():
        images = shift_images(images, dx, dy)
        if response is not None:
            per_dx, per_dy = (torch.tensor(r, dtype=targets.dtype) for r in response)
            targets = targets + dx[:, None].to(targets.dtype) * per_dx + dy[:, None].to(targets.dtype) * per_dy
    return images.contiguous(memory_format=torch.channels_last), targets


class GradientDataModule(L.LightningDataModule):
    def __init__(self, dataset_dir: Path, batch_size: int, image_size: int = 224, jitter_px: int = 0,
                 seed: int = 0, n_outputs: int = 3, shift_response: tuple | None = None) -> None:
        super().__init__()
        self.dataset_dir = Path(dataset_dir)
        self.batch_size, self.image_size, self.jitter_px, self.seed = batch_size, image_size, jitter_px, seed
        self.shift_response = shift_response  # how the targets move with a jittered image (targets.py)
        self.targets = TARGETS[:n_outputs]
        self.train_set: GradientImages | None = None
        self.val_set: GradientImages | None = None

    def setup(self, stage: str | None = None) -> None:
        if self.train_set is not None:
            return
        samples = read_samples(self.dataset_dir / "samples.csv", ("split", "image", *self.targets))
        for split in ("train", "val"):
            rows = samples[samples.split == split]
            images = normalised_channels_last(load_images(self.dataset_dir, rows.image.tolist(), self.image_size))
            targets = torch.tensor(rows[list(self.targets)].to_numpy(), dtype=torch.float32)
            targets = targets * torch.tensor(TARGET_SCALES[:len(self.targets)])
            setattr(self, f"{split}_set", GradientImages(images, targets))

    def train_dataloader(self) -> DataLoader:
        return DataLoader(self.train_set, batch_size=self.batch_size,
                          collate_fn=functools.partial(collate_shifted, response=self.shift_response),
                          sampler=EpochShuffle(len(self.train_set), self.seed, self.jitter_px))

    def val_dataloader(self) -> DataLoader:
        return DataLoader(self.val_set, batch_size=self.batch_size, shuffle=False, collate_fn=collate_shifted)
