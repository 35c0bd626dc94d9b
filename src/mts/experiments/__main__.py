"""The command line: `python -m mts.experiments +experiment=NAME [key=value ...]` (also `mts ...`)."""

from __future__ import annotations

from mts.cli.app import command_line
from mts.experiments.run import run

main = command_line(run)

if __name__ == "__main__":
    main()
