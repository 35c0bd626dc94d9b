"""Writing run outputs: whole files appear atomically, so a crash never leaves half a CSV."""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd

FLOAT_FORMAT = "%.10g"  # fixed formatting keeps same-seed CSVs byte-identical


def write_csv(rows: list[dict] | pd.DataFrame, path: Path) -> Path:
    frame = rows if isinstance(rows, pd.DataFrame) else pd.DataFrame(rows)
    tmp = path.with_name(f".{path.name}.tmp")
    frame.to_csv(tmp, index=False, float_format=FLOAT_FORMAT, lineterminator="\n")
    os.replace(tmp, path)
    return path


def write_text(text: str, path: Path) -> Path:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
    return path
