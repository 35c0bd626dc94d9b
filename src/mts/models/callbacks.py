"""Lightning callbacks of our own: the training clock and one progress bar for the whole training."""

from __future__ import annotations

import json
import time
from pathlib import Path

from lightning.pytorch.callbacks import Callback
from tqdm import tqdm

from mts.core.files import write_text


class TrainTimer(Callback):
    """Counts training images and the time of the training batches' part of each epoch
    (after `warmup_batches` untimed batches, for benchmarks), and each epoch's wall time.

    Lightning runs the validation loop before `on_train_epoch_end`, so the clock stops when
    validation starts (or at the epoch's end when there is none).

    With a `record` file, every finished epoch's figures are written there, and a resumed
    training takes back those of the epochs its checkpoint holds: its totals are the whole
    training's, not only the resumed part's. (The epoch's last.ckpt is written just after, by
    the checkpoint callbacks, which Lightning runs last: a kill between the two leaves figures
    for an epoch the checkpoint lacks, which the resume drops and times again.)
    """

    def __init__(self, warmup_batches: int = 0, record: Path | None = None) -> None:
        self.warmup_batches, self._batches, self.record = warmup_batches, 0, record
        self.epochs: dict[int, dict[str, float]] = {}  # finished: train images, train seconds, wall seconds
        self._images, self._seconds, self._t0, self._epoch_t0 = 0, 0.0, None, 0.0
        self.earlier_wall_s, self._taken_back = 0.0, False  # wall seconds of the epochs before a resume

    @property
    def images(self) -> int:
        return int(sum(e["images"] for e in self.epochs.values())) + self._images

    @property
    def seconds(self) -> float:
        return sum(e["seconds"] for e in self.epochs.values()) + self._seconds

    def on_train_start(self, trainer, pl_module) -> None:
        self._take_back(trainer)
        # A resume inside an epoch (a checkpoint every n steps) gets no on_train_epoch_start:
        # the clocks start here, and that epoch's figures cover its part after the resume.
        self._t0 = self._epoch_t0 = time.perf_counter()

    def on_fit_end(self, trainer, pl_module) -> None:
        if not self._taken_back:  # a resume that found the training complete trains no epoch
            self._take_back(trainer)

    def _take_back(self, trainer) -> None:
        """The record's epochs that the restored checkpoint holds (those before its epoch)."""
        self._taken_back = True
        if self.record is not None and self.record.exists():
            finished = json.loads(self.record.read_text())
            self.epochs = {int(n): e for n, e in finished.items() if int(n) < trainer.current_epoch}
        self.earlier_wall_s = sum(e["wall_s"] for e in self.epochs.values())

    def on_train_epoch_start(self, trainer, pl_module) -> None:
        self._t0 = self._epoch_t0 = time.perf_counter()
        self._images, self._seconds = 0, 0.0

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx) -> None:
        self._batches += 1
        if self._batches <= self.warmup_batches:  # run, not timed: the clock restarts after it
            self._t0 = time.perf_counter()
            return
        self._images += len(batch[1])

    def _stop(self) -> None:
        if self._t0 is not None:
            self._seconds += time.perf_counter() - self._t0
            self._t0 = None

    def on_validation_epoch_start(self, trainer, pl_module) -> None:
        self._stop()

    def on_train_epoch_end(self, trainer, pl_module) -> None:
        self._stop()
        self.epochs[trainer.current_epoch] = {"images": self._images, "seconds": self._seconds,
                                              "wall_s": time.perf_counter() - self._epoch_t0}
        self._images, self._seconds = 0, 0.0
        if self.record is not None:
            write_text(json.dumps(self.epochs, indent=1) + "\n", self.record)


class TrainingProgress(Callback):
    """One bar over every training batch of every epoch, so its ETA is the whole training's
    (Lightning's own bar restarts each epoch). A resumed training starts the bar where it stopped."""

    def __init__(self) -> None:
        self._bar: tqdm | None = None

    def on_train_epoch_start(self, trainer, pl_module) -> None:
        if self._bar is None:
            per_epoch = int(trainer.num_training_batches)
            self._bar = tqdm(total=per_epoch * trainer.max_epochs, initial=per_epoch * trainer.current_epoch,
                             desc="training", unit="batch", dynamic_ncols=True)
        self._bar.set_postfix(epoch=f"{trainer.current_epoch + 1}/{trainer.max_epochs}", refresh=False)

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx) -> None:
        self._bar.update(1)

    def on_validation_epoch_end(self, trainer, pl_module) -> None:
        if self._bar is not None and "val/mse" in trainer.callback_metrics:
            self._bar.set_postfix(epoch=f"{trainer.current_epoch + 1}/{trainer.max_epochs}",
                                  val_mse=f"{float(trainer.callback_metrics['val/mse']):.3f}")

    def on_fit_end(self, trainer, pl_module) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
