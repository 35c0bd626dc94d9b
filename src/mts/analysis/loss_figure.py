"""`fig3_loss.png/.pdf`: train and validation MSE per epoch, as the paper's Fig. 3.

Drawn from `csv/metrics.csv` and `metrics.json` alone.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.pyplot as plt

import pandas as pd

from mts.analysis.plotting import save_figure
from mts.paper_numbers import FINAL_TRAIN_MSE, FINAL_VAL_MSE


def epoch_table(metrics_csv: Path) -> pd.DataFrame:
    """One row per epoch with train/mse and the val/* metrics (Lightning logs them on two rows)."""
    raw = pd.read_csv(metrics_csv)
    return raw.groupby("epoch").agg("last").reset_index()


def draw_loss_figure(model_dir: Path) -> list[Path]:
    table = epoch_table(model_dir / "csv" / "metrics.csv")
    meta = json.loads((model_dir / "metrics.json").read_text())
    epochs = table.epoch + 1
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.plot(epochs, table["train/mse"], label="train MSE", color="tab:blue")
    ax.plot(epochs, table["val/mse"], label="validation MSE", color="tab:orange")
    last = epochs.iloc[-1]
    ax.scatter([last], [FINAL_TRAIN_MSE], marker="*", s=120, color="tab:blue", edgecolor="black",
               zorder=5, label=f"paper final train ({FINAL_TRAIN_MSE})")
    ax.scatter([last], [FINAL_VAL_MSE], marker="*", s=120, color="tab:orange", edgecolor="black",
               zorder=5, label=f"paper final validation ({FINAL_VAL_MSE})")
    ax.set_yscale("log")
    ax.set_xlabel("epoch")
    ax.set_ylabel("MSE per element [(1/m)²]")
    init = "ImageNet-pretrained" if meta["pretrained"] else "random init (no ImageNet weights)"
    final = meta["final"]
    ax.set_title(f"Fine-tuning loss: {init}, {meta['precision']}\n"
                 f"final train {final['train/mse']:.3f}, validation {final['val/mse']:.3f}", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return save_figure(fig, model_dir, "fig3_loss")
