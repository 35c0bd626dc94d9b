"""What this process holds: resident memory and open file descriptors (Linux /proc; NaN elsewhere)."""

from __future__ import annotations

import os
from pathlib import Path

_PAGE = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096


def resident_mb() -> float:
    """Resident set size in MiB, now (not the peak)."""
    try:
        return int(Path("/proc/self/statm").read_text().split()[1]) * _PAGE / 2**20
    except OSError:
        return float("nan")


def open_fds() -> float:
    """Open file descriptors of this process."""
    try:
        return float(len(os.listdir("/proc/self/fd")) - 1)  # less the one listdir itself holds
    except OSError:
        return float("nan")
