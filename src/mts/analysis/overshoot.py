"""Deep-3DMTS running past the best view, from series runs' files.

An overshoot is a Deep-3DMTS trial that ended by the size stop (`size_reached`): the camera kept
approaching after the view the baseline stops at. The paper had none. This module counts them
per run, judges each run against the Table 3 criteria, and draws the gradient norm against the
fruit size along every trajectory (the CNN's against the array's), the overshooting trials
marked, so a reader sees where the CNN's gradient fails to vanish.

    python -m mts.analysis.overshoot OUT_DIR LABEL=RUN_DIR [LABEL=RUN_DIR ...]

writes overshoot.csv, overshoot.md and grad_vs_size.png/.pdf into OUT_DIR (one panel per label),
and past_optimum.png/.pdf for the runs that `python -m mts.pipeline.array_probe` probed.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from mts.analysis.markdown import markdown_table
from mts.analysis.plotting import save_figure
from mts.analysis.run_files import read_table
from mts.analysis.run_methods import read_run_methods
from mts.analysis.table3 import GRADIENT_CONVERGED, SIZE_REACHED, table3_criteria
from mts.core.errors import exit_status_of
from mts.core.files import write_csv, write_text

SIZE_BINS = (0.0, 0.25, 0.28, 0.30, 0.33, 0.36, 1.0)  # fruit-size bands of the gradient table


def overshooting_trials(trials: pd.DataFrame, method: str) -> list[int]:
    """The method's trials that ended by the size stop, in trial order."""
    deep = trials[trials.method == method]
    return sorted(deep.trial[deep.stop_reason == SIZE_REACHED].tolist())


def run_summary(run_dir: Path) -> dict:
    """One run's overshoots, largest final size, Table 3 criteria and mean steps until the view
    first cleared (over the trials where it did) of the studied method (the first compared one:
    Deep-3DMTS by default), the last beside the reference's."""
    trials = read_table(run_dir / "trials.csv")
    measures = read_table(run_dir / "trial_measures.csv")
    names = read_run_methods(run_dir)
    deep = trials[trials.method == names.studied]
    criteria = table3_criteria(trials, names.studied, names.reference)
    row = {"trials": int(len(deep)), "overshoots": len(overshooting_trials(trials, names.studied)),
           "baseline_overshoots": int((trials[trials.method == names.reference].stop_reason == SIZE_REACHED).sum()),
           "max_final_size_pct": 100 * float(deep.final_size.max())}
    columns = ("clear_per_12", "position_delta_mm", "size_delta_pp", "final_size_pct", "growth")
    row.update({column: float(value) for column, value in zip(columns, criteria.value)})
    row["criteria_hold"] = bool(criteria.holds.all())
    for key, method in (("steps_to_clear", names.studied), ("baseline_steps_to_clear", names.reference)):
        row[key] = float(measures.steps_to_clear[measures.method == method].mean())
    return row


def measured_poses(at_deep: pd.DataFrame) -> pd.DataFrame:
    """The probed poses where the array measured a gradient (not those where it lost the fruit)."""
    return at_deep.dropna(subset=["array_x", "array_y", "array_z"])


def steering(at_deep: pd.DataFrame) -> dict:
    """How the CNN steers where it went, against the array measured at the same poses
    (`array_at_deep_poses.csv` of `python -m mts.pipeline.array_probe`; camera frame, z forward).
    `lateral_gain`: the median over the poses of the CNN's sideways gradient projected on the
    array's, over the array's squared norm (1: it moves sideways as far as 3DMTS would, 0: not at
    all); `lateral_cos`: the median cosine of the two sideways directions; `forward_gain`: the
    median ratio of the forward components. Poses where the array lost the fruit are left out."""
    rows = measured_poses(at_deep)
    cnn, array = rows[["cnn_x", "cnn_y"]].to_numpy(float), rows[["array_x", "array_y"]].to_numpy(float)
    dot, norm = (cnn * array).sum(axis=1), np.linalg.norm(array, axis=1)
    return {"poses": int(len(rows)), "lateral_gain": float(np.median(dot / norm ** 2)),
            "lateral_cos": float(np.median(dot / norm / np.linalg.norm(cnn, axis=1))),
            "forward_gain": float(np.median(rows.cnn_z / rows.array_z))}


APPROACH_STEPS = (1, 19)  # the steps that take the camera round the leaves (docs/overshoot.md)
MIN_WAY_ROUND = 1.0  # 1/m: a trial's mean sideways component below this sets no way round


def way_round(at_deep: pd.DataFrame) -> dict:
    """Whether the CNN goes round the leaves the way the array would, trial by trial: for each
    trial and sideways axis whose mean array component over steps 1-19 exceeds 1 /m, whether the
    CNN's mean component there has its sign. `way_round_pairs`: the (trial, axis) pairs judged;
    `way_round_same`: the share of them the CNN got right (NaN where none was judged)."""
    rows = measured_poses(at_deep)
    rows = rows[rows.step.between(*APPROACH_STEPS)]
    means = rows.groupby("trial")[["array_x", "array_y", "cnn_x", "cnn_y"]].mean()
    judged = same = 0
    for axis in "xy":
        array, cnn = means[f"array_{axis}"], means[f"cnn_{axis}"]
        sets_way = array.abs() > MIN_WAY_ROUND
        judged += int(sets_way.sum())
        same += int((np.sign(array[sets_way]) == np.sign(cnn[sets_way])).sum())
    return {"way_round_pairs": judged, "way_round_same": same / judged if judged else float("nan")}


def gradient_by_size(trajectories: pd.DataFrame) -> pd.DataFrame:
    """Median gradient norm and step count per fruit-size band, for each method."""
    bands = pd.cut(trajectories.fruit_size, SIZE_BINS, right=False)
    grouped = trajectories.groupby([trajectories.method, bands], observed=False).grad_norm
    return pd.DataFrame({"median_grad_norm": grouped.median(), "steps": grouped.count()}).reset_index()


def replay_stop_rule(trials: pd.DataFrame, trajectories: pd.DataFrame, window: int, grad_stop: float,
                     method: str, reference: str, size_stop: float = 0.40) -> pd.DataFrame:
    """Where another gradient stop rule would have ended each trajectory of `method`.

    A stop rule only cuts a trajectory short, so wherever the rule fires at or before the
    recorded end the cut trajectory is exactly what a run with that rule records (`exact`); a
    rule that has not fired by then is judged at the recorded end (`exact` False). Returns one
    row per trial: the stop step and reason, the final size and the distance to the baseline's
    end point [mm].
    """
    rows = []
    base_ends = trials[trials.method == reference].set_index("trial")[["final_x", "final_y", "final_z"]]
    for trial, path in trajectories[trajectories.method == method].groupby("trial"):
        path = path.sort_values("step")
        norms = path.grad_norm.to_numpy()
        means = pd.Series(norms).rolling(window).mean().to_numpy()
        sizes = path.fruit_size.to_numpy()
        fires = np.flatnonzero((sizes >= size_stop) | (means < grad_stop))
        end = int(fires[0]) if len(fires) else len(path) - 1
        last = path.iloc[end]
        reason = SIZE_REACHED if sizes[end] >= size_stop else (GRADIENT_CONVERGED if len(fires) else "not_fired")
        delta = last[["x", "y", "z"]].to_numpy(float) - base_ends.loc[trial].to_numpy(float)
        rows.append({"trial": trial, "stop_step": int(last.step), "stop_reason": reason, "exact": bool(len(fires)),
                     "final_size_pct": 100 * float(last.fruit_size),
                     "final_position_delta_mm": 1000 * float(np.linalg.norm(delta))})
    return pd.DataFrame(rows)


def _panel(ax, run_dir: Path, title: str, grad_stop: float) -> None:
    trials = read_table(run_dir / "trials.csv")
    paths = read_table(run_dir / "trajectories.csv")
    names = read_run_methods(run_dir)
    over = set(overshooting_trials(trials, names.studied))
    base = paths[paths.method == names.reference]
    ax.scatter(100 * base.fruit_size, base.grad_norm, s=4, color="tab:gray", alpha=0.5,
               label=names.labels[names.reference])
    deep = paths[paths.method == names.studied]
    ax.scatter(100 * deep.fruit_size, deep.grad_norm, s=4, color="tab:blue", alpha=0.5,
               label=names.labels[names.studied])
    for n, trial in enumerate(sorted(over)):
        path = deep[deep.trial == trial].sort_values("step")
        ax.plot(100 * path.fruit_size, path.grad_norm, "-", color="tab:red", linewidth=1.2,
                label="overshooting trials" if n == 0 else None)
    ax.axhline(grad_stop, color="black", linestyle=":", linewidth=1, label=f"stop threshold {grad_stop:g}")
    ax.set_xlim(10, 50)
    ax.set_ylim(0, 15)
    ax.set_title(f"{title}: {len(over)} of {trials.trial.nunique()} overshoot", fontsize=9)
    ax.set_xlabel("fruit size [% image]")
    ax.set_ylabel("‖∇f‖ [1/m]")
    ax.grid(alpha=0.3)


def grad_vs_size_figure(runs: dict[str, Path], out_dir: Path, grad_stop: float = 1.5) -> list[Path]:
    """One panel per run: every step's gradient norm against its fruit size, both methods."""
    n = len(runs)
    cols = min(n, 4)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.6 * rows), squeeze=False)
    for ax, (label, run_dir) in zip(axes.flat, runs.items()):
        _panel(ax, run_dir, label, grad_stop)
    for ax in axes.flat[n:]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7, loc="upper left")
    fig.suptitle("Gradient norm against fruit size along the trajectories (sizes 10-50 % of the image)")
    fig.tight_layout()
    return save_figure(fig, out_dir, "grad_vs_size")


def past_optimum_figure(probes: dict[str, Path], out_dir: Path) -> list[Path]:
    """The forward gradient component along the optical axis through the baseline's best view
    (`past_optimum.csv` of `python -m mts.pipeline.array_probe`): the array's, which turns
    back past the best view, and each model's CNN, median and interquartile band over trials."""
    fig, (ax_z, ax_size) = plt.subplots(1, 2, figsize=(11, 4))
    colours = plt.cm.tab10(np.arange(len(probes) + 1) % 10)
    for n, (label, path) in enumerate(probes.items()):
        ray = read_table(path)
        by = ray.groupby("offset_cm")
        sources = [("array_z", "3DMTS array", "tab:gray")] if n == 0 else []
        for column, name, colour in [*sources, ("cnn_z", f"CNN: {label}", colours[n + 1])]:
            q = by[column].quantile([0.25, 0.5, 0.75]).unstack()
            ax_z.plot(q.index, q[0.5], color=colour, label=name)
            ax_z.fill_between(q.index, q[0.25], q[0.75], color=colour, alpha=0.2)
        if n == 0:
            ax_size.plot(by.fruit_size.median().index, 100 * by.fruit_size.median(), color="tab:red")
    ax_z.axhline(0, color="black", linewidth=0.8)
    ax_z.axvline(0, color="black", linestyle=":", linewidth=0.8)
    ax_z.set_xlabel("camera moved along its optical axis from the baseline's end [cm]")
    ax_z.set_ylabel("forward gradient component ∇f_z [1/m]")
    ax_z.set_ylim(-25, 20)
    ax_z.grid(alpha=0.3)
    ax_z.legend(fontsize=8)
    ax_size.set_xlabel("camera moved along its optical axis from the baseline's end [cm]")
    ax_size.set_ylabel("fruit size [% image], median")
    ax_size.grid(alpha=0.3)
    fig.suptitle("Past the best view the array's gradient points back; does the CNN's?")
    fig.tight_layout()
    return save_figure(fig, out_dir, "past_optimum")


def write_overshoot_report(runs: dict[str, Path], out_dir: Path) -> pd.DataFrame:
    """The runs' overshoot table (with the CNN's steering and way round where `array_probe` probed
    the run), the gradient-by-size figure and, for probed runs, the past-optimum figure."""
    def row(label: str, run_dir: Path) -> dict:
        measured = {"run": label, **run_summary(run_dir)}
        probed = run_dir / "array_at_deep_poses.csv"
        if probed.is_file():
            at_deep = read_table(probed)
            measured.update(steering(at_deep) | way_round(at_deep))
        return measured

    table = pd.DataFrame([row(label, run_dir) for label, run_dir in runs.items()])
    out_dir.mkdir(parents=True, exist_ok=True)  # after the runs were read: a folder it cannot read leaves none
    write_csv(table, out_dir / "overshoot.csv")
    write_text("# Deep-3DMTS overshoots (trials ending by the size stop) and the Table 3 criteria\n\n"
               + markdown_table(table, float_format="{:.2f}"), out_dir / "overshoot.md")
    grad_vs_size_figure(runs, out_dir)
    probes = {label: run_dir / "past_optimum.csv" for label, run_dir in runs.items()
              if (run_dir / "past_optimum.csv").is_file()}
    if probes:
        past_optimum_figure(probes, out_dir)
    return table


def main(argv: list[str]) -> int:
    runs = dict(arg.split("=", 1) for arg in argv[1:] if "=" in arg)
    if len(argv) < 2 or len(runs) != len(argv) - 1 or not all((Path(p) / "trials.csv").is_file()
                                                              for p in runs.values()):
        print("usage: python -m mts.analysis.overshoot OUT_DIR LABEL=RUN_DIR [LABEL=RUN_DIR ...]"
              "  (series run folders holding trials.csv)", file=sys.stderr)
        return 2

    def report() -> None:
        table = write_overshoot_report({k: Path(v) for k, v in runs.items()}, Path(argv[0]))
        print(markdown_table(table, float_format="{:.2f}"))

    return exit_status_of(report)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
