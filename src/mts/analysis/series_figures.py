"""Figures 4-6 of the paper, drawn from a series run's CSVs (and its saved start images).

The reference method's paths (the 3DMTS baseline) are dashed, the studied method's (Deep-3DMTS)
solid, any further method's dotted or dash-dotted; the fruit is a red sphere; leaves are not
drawn (as in the paper). The methods and their labels come from the run's settings.json.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from mts.analysis.plotting import draw_fruit, save_figure, set_equal_3d
from mts.analysis.run_files import read_table
from mts.analysis.run_methods import RunMethodNames

FURTHER_STYLES = (":", "-.", (0, (5, 1, 1, 1, 1, 1)), (0, (1, 3)))
TITLE_WIDTH = 80  # characters a line of a panel title that lists methods holds


def _styles(names: RunMethodNames) -> dict[str, object]:
    """Each method's line style: the reference dashed, the compared ones solid, dotted, ..."""
    styles = {names.reference: "--"}
    for n, method in enumerate(names.compared):
        styles[method] = "-" if n == 0 else FURTHER_STYLES[(n - 1) % len(FURTHER_STYLES)]
    return styles


def _drawn(names: RunMethodNames) -> list[str]:
    """The compared methods, then the reference (the order of the legends), each once."""
    return list(dict.fromkeys([*names.compared, names.reference]))


def _path(trajectories: pd.DataFrame, trial: int, method: str) -> pd.DataFrame:
    return trajectories[(trajectories.trial == trial) & (trajectories.method == method)].sort_values("step")


def _fruit(trials: pd.DataFrame) -> np.ndarray:
    return trials[["fruit_x", "fruit_y", "fruit_z"]].iloc[0].to_numpy(float)


def _load(run_dir: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    return read_table(run_dir / "trials.csv"), read_table(run_dir / "trajectories.csv")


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


def _set_wrapped_title(ax, title: str) -> None:
    """A title that names a series' methods wraps at TITLE_WIDTH characters: a series of many
    methods names them all, where one line would squeeze the panels (the paper's pair fits)."""
    ax.set_title(textwrap.fill(title, TITLE_WIDTH))


def _label_size_axes(ax, title: str | None, ncol: int, fontsize: int = 7) -> None:
    ax.set_xlabel("guidance step")
    ax.set_ylabel("fruit size [% image]")
    if title:
        _set_wrapped_title(ax, title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=fontsize, ncol=ncol)


def _draw_paths(ax, trajectories: pd.DataFrame, trial_ids, names: RunMethodNames, methods=None,
                colours=None) -> list[np.ndarray]:
    points = []
    colours = colours or plt.cm.tab10(np.arange(len(trial_ids)) % 10)
    styles = _styles(names)
    for colour, trial in zip(colours, trial_ids):
        for method in methods or _drawn(names):
            xyz = _path(trajectories, trial, method)[["x", "y", "z"]].to_numpy()
            style = styles[method]
            label = f"trial {trial} {names.labels[method]}"
            ax.plot(xyz[:, 0], xyz[:, 1], xyz[:, 2], linestyle=style, color=colour, linewidth=1.4, label=label)
            points.append(xyz)
    return points


def fig4_series1(run_dir: Path, examples: list[int], names: RunMethodNames) -> list[Path]:
    trials, trajectories = _load(run_dir)
    examples = [e for e in examples if e in set(trials.trial)]
    fig = plt.figure(figsize=(13, 9))
    grid = fig.add_gridspec(2, max(len(examples), 2), height_ratios=(1.6, 1))
    half = max(len(examples), 2) // 2
    ax3d = fig.add_subplot(grid[0, :half], projection="3d")
    ax_size = fig.add_subplot(grid[0, half:])
    colours = plt.cm.tab10(np.arange(len(examples)) % 10)
    points = _draw_paths(ax3d, trajectories, examples, names, colours=list(colours))
    _finish_3d(ax3d, trials, points)
    styles = _styles(names)
    ax3d.set_title(f"Trajectories: {names.labels[names.studied]} solid, {names.labels[names.reference]} dashed; "
                   "fruit red")
    for number, (colour, trial) in enumerate(zip(colours, examples), start=1):
        for method in _drawn(names):
            path = _path(trajectories, trial, method)
            ax_size.plot(path.step, 100 * path.fruit_size, linestyle=styles[method], color=colour,
                         label=f"Ex {number} {names.labels[method]}")
    _label_size_axes(ax_size, "Fruit size over the trajectories", ncol=2)
    for column, (number, trial) in enumerate(zip(range(1, len(examples) + 1), examples)):
        ax = fig.add_subplot(grid[1, column])
        image_file = run_dir / "start_images" / f"trial_{trial:02d}.png"
        if image_file.exists():
            ax.imshow(plt.imread(image_file))
        start = trials[(trials.trial == trial) & (trials.method == names.studied)].iloc[0]
        ax.set_title(f"Ex {number} start: {100 * start.start_size:.2f} % visible", fontsize=9)
        ax.axis("off")
    fig.suptitle("Fig. 4: examples from Series 1")
    return save_figure(fig, run_dir, "fig4_series1")


def fig5_series2(run_dir: Path, names: RunMethodNames) -> list[Path]:
    trials, trajectories = _load(run_dir)
    trial_ids = sorted(trials.trial.unique())
    fig, ax3d, ax_size = _paths_and_sizes((9, 11), vertical=True)
    colours = list(plt.cm.tab20(np.arange(len(trial_ids)) % 20))
    points = _draw_paths(ax3d, trajectories, trial_ids, names, methods=names.compared, colours=colours)
    reference = names.labels[names.reference]
    base_ends = trials[trials.method == names.reference].set_index("trial").loc[trial_ids,
                                                                               ["final_x", "final_y", "final_z"]]
    ax3d.scatter(base_ends.final_x, base_ends.final_y, base_ends.final_z, s=50, facecolors="none",
                 edgecolors=colours, linewidths=1.5, label=f"{reference} end points")
    _finish_3d(ax3d, trials, points)
    compared = ", ".join(names.labels[m] for m in names.compared)
    _set_wrapped_title(ax3d, f"{compared} trajectories; {reference} end points as circles; fruit red")
    styles = _styles(names)
    single = len(names.compared) == 1  # the paper's figure: a legend entry per trial
    for colour, trial in zip(colours, trial_ids):
        for method in names.compared:
            path = _path(trajectories, trial, method)
            ax_size.plot(path.step, 100 * path.fruit_size, linestyle=styles[method], color=colour,
                         label=f"trial {trial}" if single else None)
    if not single:  # several methods: a legend entry per method (its line style); colours are trials
        for method in names.compared:
            ax_size.plot([], [], linestyle=styles[method], color="black", label=names.labels[method])
    _label_size_axes(ax_size, f"Fruit size over the {compared} trajectories", ncol=4 if single else 1)
    fig.suptitle("Fig. 5: Series 2 (random start offsets)")
    return save_figure(fig, run_dir, "fig5_series2")


def fig6_variation(run_dir: Path, names: RunMethodNames) -> list[Path]:
    trials, trajectories = _load(run_dir)
    steps = trials.pivot(index="trial", columns="method", values="steps")
    saved = steps[names.reference] - steps[names.studied]
    trial = int(saved.idxmax())
    fig, ax3d, ax_size = _paths_and_sizes((12, 5.5), vertical=False)
    points = _draw_paths(ax3d, trajectories, [trial], names, colours=["tab:blue"])
    for xyz in points:
        ax3d.scatter(*xyz[-1], color="tab:blue", s=20)
    _finish_3d(ax3d, trials, points)
    ax3d.legend(fontsize=8)
    styles = _styles(names)
    for method in _drawn(names):
        path = _path(trajectories, trial, method)
        ax_size.plot(path.step, 100 * path.fruit_size, linestyle=styles[method], color="tab:blue",
                     label=f"{names.labels[method]} ({int(steps.loc[trial, method])} steps)")
    _label_size_axes(ax_size, None, ncol=1, fontsize=8)
    studied, reference = names.labels[names.studied], names.labels[names.reference]
    fig.suptitle(f"Fig. 6: trial {trial}, where {studied} saved the most steps ({int(saved.max())}); "
                 f"{studied} solid, {reference} dashed")
    return save_figure(fig, run_dir, "fig6_variation")


def mobility_along_paths(run_dir: Path, names: RunMethodNames) -> list[Path]:
    """The arm's manipulability m(x) (1: as at its home joints) over the steps of every trial, a
    panel per method: each trial thin, the mean over the trials still running thick."""
    _, trajectories = _load(run_dir)
    methods = [m for m in names.names if m in set(trajectories.method)]
    fig, axes = plt.subplots(1, len(methods), figsize=(4.2 * len(methods), 3.8), sharey=True, squeeze=False)
    for ax, method in zip(axes[0], methods):
        rows = trajectories[trajectories.method == method]
        for _, path in rows.groupby("trial"):
            ax.plot(path.step, path.manipulability, color="tab:grey", linewidth=0.6, alpha=0.6)
        mean = rows.groupby("step").manipulability.mean()
        ax.plot(mean.index, mean.values, color="tab:blue", linewidth=2.0, label="mean of the trials still running")
        ax.set_title(names.labels[method], fontsize=9)
        ax.set_xlabel("step")
    axes[0][0].set_ylabel("manipulability m(x) / m(home)")
    axes[0][0].legend(fontsize=7)
    fig.suptitle("Manipulability along the paths")
    return save_figure(fig, run_dir, "fig_manipulability")
