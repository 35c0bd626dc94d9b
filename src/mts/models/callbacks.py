"""Lightning callbacks of our own: the training clock and one progress bar for the whole training."""

from __future__ import annotations

import time

from lightning.pytorch.callbacks import Callback
from tqdm import tqdm


class TrainTimer(Callback):
    """Counts training images and the time of the training batches' part of each epoch
    (after `warmup_batches` untimed batches, for benchmarks).

    Lightning runs the validation loop before `on_train_epoch_end`, so the clock stops when
    validation starts (or at the epoch's end when there is none).
    """

    def __init__(self, warmup_batches: int = 0) -> None:
        self.images, self.seconds, self._t0 = 0, 0.0, None
        self.warmup_batches, self._batches = warmup_batches, 0

    def on_train_epoch_start(self, trainer, pl_module) -> None:
        self._t0 = time.perf_counter()

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx) -> None:
        self._batches += 1
        if self._batches <= self.warmup_batches:  # run, not timed: the clock restarts after it
            self._t0 = time.perf_counter()
            return
        self.images += len(batch[1])

    def _stop(self) -> None:
        if self._t0 is not None:
            self.seconds += time.perf_counter() - self._t0
            self._t0 = None

    def on_validation_epoch_start(self, trainer, pl_module) -> None:
        self._stop()

    def on_train_epoch_end(self, trainer, pl_module) -> None:
        self._stop()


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
