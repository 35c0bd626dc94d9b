"""Redraw a series run's tables and figures from its files: `python -m mts.analysis.redraw RUN_DIR`."""

from __future__ import annotations

import sys
from pathlib import Path

from mts.analysis.series_report import write_series_outputs
from mts.core.errors import exit_status_of


def main(argv: list[str]) -> int:
    if len(argv) != 1 or not (Path(argv[0]) / "trials.csv").is_file():
        print("usage: python -m mts.analysis.redraw RUN_DIR  (a series run folder holding trials.csv)",
              file=sys.stderr)
        return 2
    status = exit_status_of(lambda: write_series_outputs(Path(argv[0])))
    if status == 0:
        print(f"redrew tables and figures in {argv[0]}")
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
