"""The training recipe around the network: loss, metrics, optimiser and schedule."""

from __future__ import annotations

import lightning as L
import torch
from torch import nn

from mts.models.targets import TARGETS


def r2_name(target: str) -> str:
    """r2_x, r2_y, r2_z for the gradient (the keys Fig. 3 and the sweeps read), r2_<target> after."""
    return f"r2_{target[-1]}" if target.startswith("grad_") else f"r2_{target}"


def regression_metrics(pred: torch.Tensor, target: torch.Tensor) -> dict[str, float]:
    """Per-element MSE, R² per output, and the median cosine between the predicted and true
    gradient directions."""
    pred, target = pred.float(), target.float()
    out = {"mse": float(((pred - target) ** 2).mean())}
    residual = ((pred - target) ** 2).sum(0)
    total = ((target - target.mean(0)) ** 2).sum(0)
    # R² is undefined for a target that does not vary (one validation sample, or zero rotation
    # targets at orientation_gain 0): NaN, not the -1e8 a clamped denominator gave
    r2 = torch.where(total > 1e-12, 1 - residual / total.clamp_min(1e-12), torch.nan)
    for name, r2 in zip(TARGETS, r2.tolist()):
        out[r2_name(name)] = r2
    cosine = nn.functional.cosine_similarity(pred[:, :3], target[:, :3], dim=1, eps=1e-12)
    out["median_cos"] = float(cosine.median())
    return out


class GradientRegressionModule(L.LightningModule):
    """SGD with momentum on the summed squared error; lr multiplied by `lr_decay_factor` after
    `lr_decay_epoch` epochs (the original recipe: lr 1e-5, x0.01 after epoch 25)."""

    def __init__(self, net: nn.Module, lr: float, momentum: float, lr_decay_epoch: int,
                 lr_decay_factor: float, run_config: dict | None = None) -> None:
        super().__init__()
        self.net = net
        self.save_hyperparameters(ignore=["net"])
        self._val_outputs: list[tuple[torch.Tensor, torch.Tensor]] = []

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return self.net(images)

    def training_step(self, batch, batch_idx):
        images, targets = batch
        pred = self(images).float()
        squared = (pred - targets) ** 2
        self.log("train/mse", squared.mean().detach(), on_step=False, on_epoch=True, batch_size=len(targets))
        return squared.sum()

    def validation_step(self, batch, batch_idx):
        images, targets = batch
        self._val_outputs.append((self(images).float().detach(), targets))

    def on_validation_epoch_end(self) -> None:
        if not self._val_outputs:
            return
        pred = torch.cat([p for p, _ in self._val_outputs])
        target = torch.cat([t for _, t in self._val_outputs])
        self._val_outputs.clear()
        self.log_dict({f"val/{k}": v for k, v in regression_metrics(pred, target).items()})

    def configure_optimizers(self):
        hp = self.hparams
        optimiser = torch.optim.SGD(self.net.parameters(), lr=hp.lr, momentum=hp.momentum)
        schedule = torch.optim.lr_scheduler.MultiStepLR(optimiser, milestones=[hp.lr_decay_epoch],
                                                        gamma=hp.lr_decay_factor)
        return {"optimizer": optimiser, "lr_scheduler": {"scheduler": schedule, "interval": "epoch"}}
