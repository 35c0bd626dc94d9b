"""A job's trial figures with 95 % bootstrap intervals, from its trials.csv (and timings.csv):
per method, and, for a series job, each compared method's paired differences to the reference."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from mts.analysis.bootstrap import mean_ci
from mts.analysis.run_files import read_table
from mts.analysis.run_methods import read_run_methods
from mts.analysis.table3 import SIZE_REACHED, WRONG_FRUIT, cleared, paired_rows


def _final_positions(rows: pd.DataFrame) -> np.ndarray:
    return rows[["final_x", "final_y", "final_z"]].to_numpy()


def per_trial_measures(rows: pd.DataFrame) -> dict[str, np.ndarray]:
    """One value per trial of a method: success (cleared: final occlusion <= 5 % and not on another
    fruit, as 0/1), final size in
    percent of the image, steps, the final position's distance from the mean final position of all
    trials (the spread, mm), and as 0/1 whether it overshot (ended by the size stop) or ended on
    another fruit."""
    final = _final_positions(rows)
    return {
        "success": cleared(rows).to_numpy(float),
        "overshoot": (rows.stop_reason == SIZE_REACHED).to_numpy(float),
        "wrong_fruit": (rows.stop_reason == WRONG_FRUIT).to_numpy(float),
        "final_size_pct": 100 * rows.final_size.to_numpy(float),
        "steps": rows.steps.to_numpy(float),
        "final_spread_mm": 1000 * np.linalg.norm(final - final.mean(axis=0), axis=1),
    }


def paired_measures(trials: pd.DataFrame, method: str, reference: str) -> dict[str, np.ndarray]:
    """A method against the reference on the same scenes: final-position distance (mm), final
    size difference (percentage points), step difference."""
    deep, base = paired_rows(trials, method, reference)
    return {
        "final_position_delta_mm": 1000 * np.linalg.norm(_final_positions(deep) - _final_positions(base), axis=1),
        "final_size_delta_pp": 100 * (deep.final_size - base.final_size).to_numpy(float),
        "steps_delta": (deep.steps - base.steps).to_numpy(float),
    }


def _with_ci(prefix: str, measures: dict[str, np.ndarray]) -> dict[str, float]:
    out = {}
    for name, values in measures.items():
        mean, low, high = mean_ci(values)
        out.update({f"{prefix}.{name}": mean, f"{prefix}.{name}.lo": low, f"{prefix}.{name}.hi": high})
    return out


def trial_figures(job_dir: Path) -> dict[str, float]:
    """Flat figures of a job folder that holds trials.csv; {} when it holds none."""
    if not (job_dir / "trials.csv").exists():
        return {}
    trials = read_table(job_dir / "trials.csv")
    out: dict[str, float] = {}
    for method, rows in trials.groupby("method"):
        out[f"{method}.trials"] = float(len(rows))
        out.update(_with_ci(method, per_trial_measures(rows)))
    if (job_dir / "settings.json").exists():  # a series job: each compared method against the reference
        names = read_run_methods(job_dir)
        for method in names.compared:
            measures = paired_measures(trials, method, names.reference)
            out.update(_with_ci(f"{method}.paired", measures))
            if method == names.studied:  # also as "paired", the key the older study files plot
                out.update(_with_ci("paired", measures))
    if (job_dir / "timings.csv").exists():
        timings = read_table(job_dir / "timings.csv")
        for method, rows in timings[timings.stage == "total"].groupby("method"):
            out[f"{method}.step_ms_median"] = float(rows.ms.median())
    return out
