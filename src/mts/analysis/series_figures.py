"""Figures 4-6 of the paper, drawn from a series run's CSVs (and its saved start images).

Deep-3DMTS paths are solid, baseline paths dashed, the fruit a red sphere; leaves are not drawn
(as in the paper).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from mts.analysis.plotting import draw_fruit, save_figure, set_equal_3d

DEEP, BASE = "deep_3dmts", "3dmts"


def _path(trajectories: pd.DataFrame, trial: int, method: str) -> pd.DataFrame:
    return trajectories[(trajectories.trial == trial) & (trajectories.method == method)].sort_values("step")


def _fruit(trials: pd.DataFrame) -> np.ndarray:
    return trials[["fruit_x", "fruit_y", "fruit_z"]].iloc[0].to_numpy(float)


def _load(run_dir: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    return pd.read_csv(run_dir / "trials.csv"), pd.read_csv(run_dir / "trajectories.csv")


def _paths_and_sizes(figsize: tuple[float, float], vertical: bool):
    """A figure with a 3D path panel and a fruit-size panel, stacked or side by side."""
    fig = plt.figure(figsize=figsize)
    rows, cols = (2, 1) if vertical else (1, 2)
    return fig, fig.add_subplot(rows, cols, 1, projection="3d"), fig.add_subplot(rows, cols, 2)


def _finish_3d(ax, trials: pd.DataFrame, points: list[np.ndarray]) -> None:
    """The fruit sphere, equal axis scales around paths and fruit, and the common view."""
    draw_fruit(ax, _fruit(trials))
    set_equal_3d(ax, np.vstack(points + [_fruit(trials)[None]]))
    ax.view_init(elev=18, azim=-125)


def _label_size_axes(ax, title: str | None, ncol: int, fontsize: int = 7) -> None:
    ax.set_xlabel("guidance step")
    ax.set_ylabel("fruit size [% image]")
    if title:
        ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=fontsize, ncol=ncol)


def _draw_paths(ax, trajectories: pd.DataFrame, trial_ids, methods=(DEEP, BASE), colours=None) -> list[np.ndarray]:
    points = []
    colours = colours or plt.cm.tab10(np.arange(len(trial_ids)) % 10)
    for colour, trial in zip(colours, trial_ids):
        for method in methods:
            xyz = _path(trajectories, trial, method)[["x", "y", "z"]].to_numpy()
            style = "-" if method == DEEP else "--"
            label = f"trial {trial} {'Deep-3DMTS' if method == DEEP else 'baseline'}"
            ax.plot(xyz[:, 0], xyz[:, 1], xyz[:, 2], style, color=colour, linewidth=1.4, label=label)
            points.append(xyz)
    return points


def fig4_series1(run_dir: Path, examples: list[int]) -> list[Path]:
    trials, trajectories = _load(run_dir)
    examples = [e for e in examples if e in set(trials.trial)]
    fig = plt.figure(figsize=(13, 9))
    grid = fig.add_gridspec(2, max(len(examples), 2), height_ratios=(1.6, 1))
    half = max(len(examples), 2) // 2
    ax3d = fig.add_subplot(grid[0, :half], projection="3d")
    ax_size = fig.add_subplot(grid[0, half:])
    colours = plt.cm.tab10(np.arange(len(examples)) % 10)
    points = _draw_paths(ax3d, trajectories, examples, colours=list(colours))
    _finish_3d(ax3d, trials, points)
    ax3d.set_title("Trajectories: Deep-3DMTS solid, baseline dashed; fruit red")
    for number, (colour, trial) in enumerate(zip(colours, examples), start=1):
        for method, style in ((DEEP, "-"), (BASE, "--")):
            path = _path(trajectories, trial, method)
            ax_size.plot(path.step, 100 * path.fruit_size, style, color=colour,
                         label=f"Ex {number} {'Deep-3DMTS' if method == DEEP else 'baseline'}")
    _label_size_axes(ax_size, "Fruit size over the trajectories", ncol=2)
    for column, (number, trial) in enumerate(zip(range(1, len(examples) + 1), examples)):
        ax = fig.add_subplot(grid[1, column])
        image_file = run_dir / "start_images" / f"trial_{trial:02d}.png"
        if image_file.exists():
            ax.imshow(plt.imread(image_file))
        start = trials[(trials.trial == trial) & (trials.method == DEEP)].iloc[0]
        ax.set_title(f"Ex {number} start: {100 * start.start_size:.2f} % visible", fontsize=9)
        ax.axis("off")
    fig.suptitle("Fig. 4: examples from Series 1")
    return save_figure(fig, run_dir, "fig4_series1")


def fig5_series2(run_dir: Path) -> list[Path]:
    trials, trajectories = _load(run_dir)
    trial_ids = sorted(trials.trial.unique())
    fig, ax3d, ax_size = _paths_and_sizes((9, 11), vertical=True)
    colours = list(plt.cm.tab20(np.arange(len(trial_ids)) % 20))
    points = _draw_paths(ax3d, trajectories, trial_ids, methods=(DEEP,), colours=colours)
    base_ends = trials[trials.method == BASE].set_index("trial").loc[trial_ids, ["final_x", "final_y", "final_z"]]
    ax3d.scatter(base_ends.final_x, base_ends.final_y, base_ends.final_z, s=50, facecolors="none",
                 edgecolors=colours, linewidths=1.5, label="baseline end points")
    _finish_3d(ax3d, trials, points)
    ax3d.set_title("Deep-3DMTS trajectories; baseline end points as circles; fruit red")
    for colour, trial in zip(colours, trial_ids):
        path = _path(trajectories, trial, DEEP)
        ax_size.plot(path.step, 100 * path.fruit_size, color=colour, label=f"trial {trial}")
    _label_size_axes(ax_size, "Fruit size over the Deep-3DMTS trajectories", ncol=4)
    fig.suptitle("Fig. 5: Series 2 (random start offsets)")
    return save_figure(fig, run_dir, "fig5_series2")


def fig6_variation(run_dir: Path) -> list[Path]:
    trials, trajectories = _load(run_dir)
    steps = trials.pivot(index="trial", columns="method", values="steps")
    saved = steps[BASE] - steps[DEEP]
    trial = int(saved.idxmax())
    fig, ax3d, ax_size = _paths_and_sizes((12, 5.5), vertical=False)
    points = _draw_paths(ax3d, trajectories, [trial], colours=["tab:blue"])
    for xyz in points:
        ax3d.scatter(*xyz[-1], color="tab:blue", s=20)
    _finish_3d(ax3d, trials, points)
    ax3d.legend(fontsize=8)
    for method, style in ((DEEP, "-"), (BASE, "--")):
        path = _path(trajectories, trial, method)
        ax_size.plot(path.step, 100 * path.fruit_size, style, color="tab:blue",
                     label=f"{'Deep-3DMTS' if method == DEEP else 'baseline'} ({int(steps.loc[trial, method])} steps)")
    _label_size_axes(ax_size, None, ncol=1, fontsize=8)
    fig.suptitle(f"Fig. 6: trial {trial}, where Deep-3DMTS saved the most steps ({int(saved.max())}); "
                 "Deep-3DMTS solid, baseline dashed")
    return save_figure(fig, run_dir, "fig6_variation")
