"""Where the Hydra YAML lives, and which experiments exist (no other dependencies)."""

from __future__ import annotations

from pathlib import Path

# conf/ sits at the repository root, beside src/ (the package is installed in editable mode).
CONF_DIR = Path(__file__).resolve().parents[2] / "conf"


def available_experiments() -> list[str]:
    return sorted(p.stem for p in (CONF_DIR / "experiment").glob("*.yaml"))
