"""A run folder's files read as data: one line naming the file when it is missing or cannot be
parsed (a folder copied in part, a file cut short), since users redraw folders that others sent."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd

from mts.core.errors import UserError, one_line


# Columns that every table and figure reading the file reads (mts.pipeline.records writes them and
# more: the scene's poses, a method's extras; tests/test_table3.py keeps the two in step). A file
# without them is not a run's; one that lacks a column only some figure reads still fails there.
NEEDED_COLUMNS = {
    "trials.csv": ("trial", "method", "steps", "final_x", "final_y", "final_z"),
    "trial_measures.csv": ("trial", "method", "steps_to_clear", "renders_per_step", "observed_steps",
                           "fallback_steps"),
    "trajectories.csv": ("trial", "method", "step"),
}
# Columns that name one row: a file holding a key twice (two runs' rows pasted together) is not a run's.
ROW_KEYS = {"trials.csv": ("trial", "method"), "trial_measures.csv": ("trial", "method")}


def read_table(path: Path) -> pd.DataFrame:
    """A run's CSV table, with the columns NEEDED_COLUMNS names for it."""
    try:
        table = pd.read_csv(path)
    except (OSError, ValueError) as err:  # pandas' parser errors are ValueErrors
        raise UserError(f"cannot read {path}: {one_line(err)}") from None
    missing = [c for c in NEEDED_COLUMNS.get(Path(path).name, ()) if c not in table.columns]
    if missing:
        raise UserError(f"{path} is not a run's {Path(path).name}: it lacks the column(s) {', '.join(missing)}")
    key = list(ROW_KEYS.get(Path(path).name, ()))
    if key and table.duplicated(key).any():
        row = table[table.duplicated(key)].iloc[0]
        raise UserError(f"{path} is not a run's {Path(path).name}: it has {', '.join(f'{k} {row[k]}' for k in key)} "
                        "more than once")
    return table


def read_json(path: Path) -> Any:
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError) as err:
        raise UserError(f"cannot read {path}: {one_line(err)}") from None
