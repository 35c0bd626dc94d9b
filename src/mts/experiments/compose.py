"""Configs composed by Hydra inside a run: one per series for `+experiment=paper`, one per recipe
for `+experiment=bench`. Each is what the same command line with the changed overrides would
compose, so group overrides (`renderer=egl`) and deletions (`~key`) reach it too."""

from __future__ import annotations

from omegaconf import DictConfig

from mts.core.conf_files import hydra_ready, running_search_path, searchpath_override, split_override, user_folders


def compose_config(overrides: list[str], replacing: str, value: str) -> DictConfig:
    """The config of `overrides` with the override of key `replacing` (if any) replaced by
    `replacing=value` (`+` added for the experiment, which the primary config has no default for)."""
    return compose_overrides(changed_overrides(overrides, {replacing: value}))


def changed_overrides(overrides: list[str], changes: dict[str, str]) -> list[str]:
    """`overrides` with each key of `changes` set to its value (its own overrides dropped)."""
    kept = [o for o in overrides if split_override(o)[0] not in changes]
    added = [f"{'+' if key == 'experiment' else ''}{key}={value}" for key, value in changes.items()]
    return [*added, *kept]


def compose_overrides(overrides: list[str]) -> DictConfig:
    """The config of `overrides`, composed on the run's search path (Hydra's compose would add
    only the shipped configs and a --config-dir, not the command line's hydra.searchpath)."""
    from hydra import compose

    searched = searchpath_override(user_folders(running_search_path()))
    with hydra_ready():
        return compose(config_name="config", overrides=[*overrides, *searched])
