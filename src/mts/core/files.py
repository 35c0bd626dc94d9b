"""Whole files appear atomically: a crash or a kill never leaves half a file under its final name.

Every writer of the package goes through `atomic_path`: the content is written to a hidden
temporary file beside the target and renamed over it in one step.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import TYPE_CHECKING, Iterator

if TYPE_CHECKING:
    import pandas as pd


FLOAT_FORMAT = "%.10g"  # fixed formatting keeps same-seed CSVs byte-identical


@contextlib.contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """A temporary path to write; renamed to `path` when the block ends without an error."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_bytes(data: bytes, path: Path) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_text(text: str, path: Path) -> Path:
    return write_bytes(text.encode(), path)


def write_csv(rows: "list[dict] | pd.DataFrame", path: Path) -> Path:
    import pandas as pd  # here, not at import: the command line's start (and every one-line refusal) skips it

    frame = rows if isinstance(rows, pd.DataFrame) else pd.DataFrame(rows)
    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False, float_format=FLOAT_FORMAT, lineterminator="\n")
    return Path(path)


def copy_file(source: Path, target: Path) -> Path:
    """A copy (never a link: a run folder's files must not alias a cache entry's)."""
    target.parent.mkdir(parents=True, exist_ok=True)
    return write_bytes(Path(source).read_bytes(), target)
