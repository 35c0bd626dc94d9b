"""Lightning checkpoints written atomically: a killed run never leaves half a last.ckpt."""

from __future__ import annotations

from pathlib import Path

from lightning.fabric.plugins.io.torch_io import TorchCheckpointIO

from mts.core.files import atomic_path


class AtomicCheckpointIO(TorchCheckpointIO):
    """Lightning's writer opens the checkpoint itself and writes into it, so a kill during the
    write leaves a truncated file that the resume then cannot load. Here it is saved to a
    temporary file that replaces the checkpoint in one rename."""

    def save_checkpoint(self, checkpoint: dict, path, storage_options=None) -> None:
        import torch

        if storage_options is not None:
            return super().save_checkpoint(checkpoint, path, storage_options)
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        # Saved through a file object: torch names the archive's root after a file *name*, which
        # for the temporary file would put a process id into the bytes.
        with atomic_path(Path(path)) as tmp, open(tmp, "wb") as handle:
            torch.save(checkpoint, handle)
