"""Eq. 1's mobility term, paired trial by trial: a sweep over controller.w2 on an arm
(conf/experiment/study_mobility.yaml) against its w2 = 0 job.

For each method and each w2 > 0: the share of paired trials whose minimum manipulability along
the path is higher than at w2 = 0, the mean final size and its drop (points), the mean of the
minimum manipulability, and the trials the arm stopped (unreachable, joint_limit). Writes
mobility_study.csv/.md and mobility_study.png/.pdf in the sweep folder.

    python -m mts.analysis.mobility_study outputs/multirun/study_mobility/<time>
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd
from omegaconf import OmegaConf

from mts.analysis.markdown import markdown_table
from mts.analysis.plotting import save_figure
from mts.analysis.sweep import job_folders
from mts.core.errors import UserError, exit_status_of
from mts.core.files import write_csv, write_text
from mts.core.run_record import RECORD, read_record, read_result
from mts.embodiment import JOINT_LIMIT, UNREACHABLE
from mts.paper_numbers import UNOCCLUDED_FINAL

KEY = "controller.w2"


def per_trial(job: Path) -> pd.DataFrame:
    """(method, trial) -> the minimum manipulability along the path, the final size and the stop."""
    trials = pd.read_csv(job / "trials.csv")
    paths = pd.read_csv(job / "trajectories.csv")
    if "manipulability" not in paths:
        raise UserError(f"{job / 'trajectories.csv'}: no manipulability column: the job ran on a body without m(x)")
    lowest = paths.groupby(["method", "trial"]).manipulability.min().rename("min_manipulability")
    return trials.set_index(["method", "trial"])[["final_size", "final_occlusion", "stop_reason"]].join(lowest)


def recorded_w2(job: Path) -> float:
    """The job's controller.w2 as it ran: from its config record, however the value was set."""
    try:
        cfg, _ = read_record(job)
    except UserError as err:
        raise UserError(f"{KEY} of job {job.name}: {err}") from None
    value = OmegaConf.select(cfg, KEY)
    try:
        return float(value)
    except (TypeError, ValueError):  # absent (None) or not a number
        raise UserError(f"{job / RECORD / 'config.yaml'}: {KEY}={value!r} is invalid: must be a number") from None


def study(sweep_dir: Path) -> pd.DataFrame:
    jobs = {}
    for job in job_folders(sweep_dir):
        result = read_result(job)
        if result is not None and result["status"] == "ok":
            jobs[recorded_w2(job)] = per_trial(job)
    if 0.0 not in jobs:
        raise UserError(f"{sweep_dir}: no finished job at {KEY}=0 to pair the others with")
    base, rows = jobs[0.0], []
    for w2, trials in sorted(jobs.items()):
        paired = trials.merge(base, left_index=True, right_index=True, suffixes=("", "_w2_0"))
        for method, group in paired.groupby(level="method"):
            rows.append({
                "w2": w2, "method": method, "trials": len(group),
                "min_manipulability_mean": group.min_manipulability.mean(),
                "higher_min_manipulability_share": (group.min_manipulability > group.min_manipulability_w2_0).mean(),
                "clear": int((group.final_occlusion <= UNOCCLUDED_FINAL).sum()),
                "final_size_pct_mean": 100 * group.final_size.mean(),
                "final_size_drop_pp": 100 * (group.final_size_w2_0.mean() - group.final_size.mean()),
                "arm_stops": int(group.stop_reason.isin([UNREACHABLE, JOINT_LIMIT]).sum()),
            })
    return pd.DataFrame(rows)


def write_study(sweep_dir: Path) -> pd.DataFrame:
    table = study(sweep_dir)
    write_csv(table, sweep_dir / "mobility_study.csv")
    write_text("# Eq. 1's mobility weight, each trial paired with its w2 = 0 run\n\n"
               + markdown_table(table, float_format="{:.3f}") + "\n", sweep_dir / "mobility_study.md")
    fig, (ax_m, ax_s) = plt.subplots(1, 2, figsize=(10, 4))
    for method, rows in table.groupby("method"):
        ax_m.plot(rows.w2, rows.min_manipulability_mean, marker="o", label=method)
        ax_s.plot(rows.w2, rows.final_size_pct_mean, marker="o", label=method)
    ax_m.set(xlabel="w2", ylabel="mean of the minimum m(x) along the path", title="Manipulability")
    ax_s.set(xlabel="w2", ylabel="mean final fruit size (%)", title="Final size")
    ax_m.legend(fontsize=8)
    fig.suptitle("Eq. 1's mobility weight on the arm")
    save_figure(fig, sweep_dir, "mobility_study")
    return table


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep_dir", type=Path)
    sweep_dir = parser.parse_args(argv).sweep_dir
    return exit_status_of(lambda: print(write_study(sweep_dir).to_string(index=False)))


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
