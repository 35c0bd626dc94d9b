"""`dataset_preview.png`: sample images from several trajectories with their gradient targets.

Each tile shows the reference image, the gradient's image-plane part (grad_x right, grad_y
down: the camera frame) as an arrow from the centre, and grad_z and the fruit size as text.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from mts.analysis.plotting import save_figure


def draw_dataset_preview(dataset_dir: Path, n_trajectories: int = 4, n_steps: int = 6) -> list[Path]:
    samples = pd.read_csv(dataset_dir / "samples.csv")
    trajectories = samples.trajectory_id.unique()
    picks = trajectories[np.linspace(0, len(trajectories) - 1, min(n_trajectories, len(trajectories))).astype(int)]
    fig, axes = plt.subplots(len(picks), n_steps, figsize=(2.1 * n_steps, 2.3 * len(picks)), squeeze=False)
    scale = max(np.abs(samples[["grad_x", "grad_y"]].to_numpy()).max(), 1e-9)
    for row, trajectory in zip(axes, picks):
        rows = samples[samples.trajectory_id == trajectory]
        chosen = rows.iloc[np.linspace(0, len(rows) - 1, min(n_steps, len(rows))).astype(int)]
        for ax, (_, s) in zip(row, chosen.iterrows()):
            image = plt.imread(dataset_dir / s.image)
            h, w = image.shape[:2]
            ax.imshow(image)
            length = 0.45 * w / scale
            ax.annotate("", xy=(w / 2 + length * s.grad_x, h / 2 + length * s.grad_y), xytext=(w / 2, h / 2),
                        arrowprops=dict(arrowstyle="->", color="blue", lw=2))
            ax.text(2, h - 4, f"gz {s.grad_z:+.1f}\np {100 * s.fruit_size:.1f}%", fontsize=7, color="black",
                    va="bottom", bbox=dict(facecolor="white", alpha=0.7, pad=1, edgecolor="none"))
            ax.set_title(f"traj {s.trajectory_id} step {s.step + 1} ({s.split})", fontsize=7)
        for ax in row:
            ax.axis("off")
    fig.suptitle("Dataset samples: arrow = (grad_x, grad_y) in the image plane, gz = grad_z [1/m], "
                 f"p = fruit size; arrows scaled to the largest ({scale:.1f} /m)", fontsize=9)
    return save_figure(fig, dataset_dir, "dataset_preview", formats=("png",))
