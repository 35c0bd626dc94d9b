"""Where the Hydra YAML lives, and which experiments exist (no other dependencies).

The YAML ships inside the package (`mts/conf/`), so an installed copy finds it from any
folder; the repository's top-level `conf` is a link to it.
"""

from __future__ import annotations

from pathlib import Path

CONF_DIR = Path(__file__).resolve().parents[1] / "conf"


def split_override(override: str) -> tuple[str, str]:
    """A command-line override's key and value: `+experiment=x` -> ("experiment", "x"),
    `~a.b` -> ("a.b", ""), `recipe=fast` -> ("recipe", "fast")."""
    key, _, value = override.partition("=")
    return key.lstrip("+~"), value


def available_options(group: str) -> list[str]:
    """The options of a config group: the names of its YAML files."""
    return sorted(p.stem for p in (CONF_DIR / group).glob("*.yaml"))


def available_experiments() -> list[str]:
    return available_options("experiment")
