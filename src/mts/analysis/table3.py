"""Table 3: a method against the run's reference method (Deep-3DMTS against the 3DMTS baseline
in the paper), from a run's `trials.csv`.

Per trial: guidance steps of the method and their signed difference to the reference (method -
reference), the distance between the two end points [mm], the start size, the method's final
size [% image] and the absolute difference of the two final sizes [points]. Rows: mean, max,
min over the trials of each column, then the example trials (Ex 1-4). table3.csv holds one such
block of rows for each compared method, named in its `method` column.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from mts.analysis.markdown import markdown_table
from mts.core.errors import UserError
from mts.paper_numbers import TABLE3, TABLE3_CRITERIA, UNOCCLUDED_FINAL

COLUMNS = ("steps", "steps_delta", "final_position_delta_mm", "start_size_pct", "final_size_pct",
           "final_size_delta_pp")
# trials.csv's stop reasons (mts.control.stopping, which this layer does not import)
SIZE_REACHED, GRADIENT_CONVERGED = "size_reached", "gradient_converged"
WRONG_FRUIT = "wrong_fruit"  # a trial that ended on another fruit (mts.control.stopping.WRONG_FRUIT)


def cleared(rows: pd.DataFrame) -> pd.Series:
    """Trials that cleared the target: final occlusion <= 5 %, and not ended on another fruit
    (whose view may leave the target unhidden but is a failure all the same)."""
    return (rows.final_occlusion <= UNOCCLUDED_FINAL) & (rows.stop_reason != WRONG_FRUIT)
HEADERS = ("Guidance steps", "Guidance steps: Δ_BL", "Final position Δ_BL [mm]",
           "Fruit size [% image]: Start", "Fruit size [% image]: Final", "Fruit size [% image]: Δ_BL")


def paired_rows(trials: pd.DataFrame, method: str, reference: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The method's rows and the reference's for the same trials, both indexed by trial in trial
    order (NaN where a trial lacks its reference row)."""
    deep = trials[trials.method == method].set_index("trial").sort_index()
    return deep, trials[trials.method == reference].set_index("trial").reindex(deep.index)


def per_trial(trials: pd.DataFrame, method: str, reference: str) -> pd.DataFrame:
    """The six Table 3 quantities for every trial that has both methods."""
    deep, base = paired_rows(trials, method, reference)
    if base.steps.isna().any():
        raise UserError(f"trials.csv lacks a {reference} row for trials " + str(list(deep.index[base.steps.isna()])))
    xyz = ["final_x", "final_y", "final_z"]
    return pd.DataFrame({
        "steps": deep.steps,
        "steps_delta": deep.steps - base.steps,
        "final_position_delta_mm": 1000 * np.sqrt(((deep[xyz] - base[xyz]) ** 2).sum(axis=1)),
        "start_size_pct": 100 * deep.start_size,
        "final_size_pct": 100 * deep.final_size,
        "final_size_delta_pp": 100 * (deep.final_size - base.final_size).abs(),
    }, index=deep.index)


def build_table3(trials: pd.DataFrame, method: str, reference: str, examples: list[int] = ()) -> pd.DataFrame:
    metrics = per_trial(trials, method, reference)
    rows = {"mean": metrics.mean(), "max": metrics.max(), "min": metrics.min()}
    for number, trial in enumerate(examples, start=1):
        if trial in metrics.index:
            rows[f"Ex {number}"] = metrics.loc[trial]
    table = pd.DataFrame(rows).T[list(COLUMNS)]
    table.index.name = "row"
    return table


def table3_markdown(table: pd.DataFrame, title: str) -> str:
    shown = table.reset_index()
    shown.columns = ["", *HEADERS]
    return f"# {title}\n\n" + markdown_table(shown, float_format="{:.2f}")


def vs_paper_markdown(table: pd.DataFrame, series: str) -> str:
    """Each of our cells beside the paper's ("ours (paper)")."""
    paper = TABLE3[series]
    rows = []
    for name, values in table.iterrows():
        reference = paper.get(name)
        cells = [f"{v:.2f}" + (f" ({reference[i]:g})" if reference else "") for i, v in enumerate(values)]
        rows.append([name, *cells])
    frame = pd.DataFrame(rows, columns=["", *HEADERS])
    return (f"# Table 3, {series}: ours (paper)\n\nOur simulator is not the paper's V-REP scene, so the "
            "numbers are to be compared in range, not copied.\n\n" + markdown_table(frame))


def table3_criteria(trials: pd.DataFrame, method: str, reference: str) -> pd.DataFrame:
    """The method's figures against our Table 3 criteria (`TABLE3_CRITERIA`), paired with the
    reference: one row per criterion with its value, threshold and whether it holds. Clear
    trials are scaled to 12."""
    deep = trials[trials.method == method]
    metrics = per_trial(trials, method, reference)
    values = (12 * float(cleared(deep).mean()),
              float(metrics.final_position_delta_mm.mean()), float(metrics.final_size_delta_pp.mean()),
              100 * float(deep.final_size.mean()), float(deep.final_size.mean() / deep.start_size.mean()))
    rows = [{"criterion": name, "value": value, "threshold": threshold,
             "holds": value >= threshold if direction == ">=" else value <= threshold}
            for (name, threshold, direction), value in zip(TABLE3_CRITERIA, values)]
    return pd.DataFrame(rows)


def methods_table(trials: pd.DataFrame, measures: pd.DataFrame, methods: list[tuple[str, str]],
                  reference: str) -> pd.DataFrame:
    """One row per method (name, label), in the run's order: the means of the six Table 3
    columns against the reference (0 for the reference itself), the trials whose final view
    cleared, the overshoot rate (trials ended by the size stop), the mean steps until the view
    first cleared (trial_measures.csv; over the trials where it did), the renders per step and the
    share of the steps that fell back to the array (a method reporting `fell_back`)."""
    rows = []
    for name, label in methods:
        own = trials[trials.method == name]
        extra = measures[measures.method == name]
        rows.append({"method": name, "label": label, "trials": len(own),
                     **per_trial(trials, name, reference).mean().to_dict(),
                     "clear": int(cleared(own).sum()),
                     "overshoot_rate": float((own.stop_reason == SIZE_REACHED).mean()),
                     "steps_to_clear": float(extra.steps_to_clear.mean()),
                     "renders_per_step": float(extra.renders_per_step.mean()),
                     "fallback_share": float(extra.fallback_steps.sum() / extra.observed_steps.sum())})
    return pd.DataFrame(rows)
