"""`baseline_trajectories.png`: 3DMTS end-effector paths around the leaf, and fruit size per step.

Drawn from `trials.csv` and `trajectories.csv` alone, so an old run folder can be redrawn.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from mts.analysis.plotting import draw_fruit, draw_leaf, save_figure, set_equal_3d


def draw_baseline_figure(run_dir: Path, method: str) -> list[Path]:
    trials = pd.read_csv(run_dir / "trials.csv")
    trajectories = pd.read_csv(run_dir / "trajectories.csv")
    trials = trials[trials.method == method]
    trajectories = trajectories[trajectories.method == method]
    fig = plt.figure(figsize=(13, 5.5))
    ax3d = fig.add_subplot(1, 2, 1, projection="3d")
    ax_size = fig.add_subplot(1, 2, 2)
    colours = plt.cm.viridis(np.linspace(0, 0.9, max(len(trials), 1)))
    points = [trials[["fruit_x", "fruit_y", "fruit_z"]].to_numpy()]
    for colour, (_, trial) in zip(colours, trials.iterrows()):
        path = trajectories[trajectories.trial == trial.trial].sort_values("step")
        xyz = path[["x", "y", "z"]].to_numpy()
        points.append(xyz)
        ax3d.plot(xyz[:, 0], xyz[:, 1], xyz[:, 2], color=colour, linewidth=1.2)
        ax3d.scatter(*xyz[-1], color=colour, s=14)
        draw_leaf(ax3d, trial[["leaf_x", "leaf_y", "leaf_z"]].to_numpy(float), trial.leaf_angle, color=colour)
        ax_size.plot(path.step, 100 * path.fruit_size, color=colour, linewidth=1.2, label=f"trial {trial.trial}")
    draw_fruit(ax3d, trials[["fruit_x", "fruit_y", "fruit_z"]].iloc[0].to_numpy(float))
    set_equal_3d(ax3d, np.vstack(points))
    ax3d.view_init(elev=20, azim=-130)
    ax3d.set_title("3DMTS end-effector paths (leaf axes as green-tinted bars, fruit red)")
    ax_size.set_xlabel("guidance step")
    ax_size.set_ylabel("fruit size [% of image]")
    ax_size.set_title(f"Fruit size per step ({len(trials)} trials)")
    ax_size.grid(alpha=0.3)
    if len(trials) <= 12:
        ax_size.legend(fontsize=7, ncol=2)
    return save_figure(fig, run_dir, "baseline_trajectories")
