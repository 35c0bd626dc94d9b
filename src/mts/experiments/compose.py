"""Configs composed by Hydra inside a run: one per series for `+experiment=paper`, one per recipe
for `+experiment=bench`. Each is what the same command line with the changed overrides would
compose, so group overrides (`renderer=egl`) and deletions (`~key`) reach it too."""

from __future__ import annotations

import contextlib

from omegaconf import DictConfig

from mts.config.files import CONF_DIR, split_override


@contextlib.contextmanager
def _hydra_ready():
    """Inside the command line Hydra is set up already; elsewhere (tests, scripts) set it up here."""
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    if GlobalHydra.instance().is_initialized():
        yield
    else:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            yield


def compose_config(overrides: list[str], replacing: str, value: str) -> DictConfig:
    """The config of `overrides` with the override of key `replacing` (if any) replaced by
    `replacing=value` (`+` added for the experiment, which the primary config has no default for)."""
    from hydra import compose

    kept = [o for o in overrides if split_override(o)[0] != replacing]
    added = f"{'+' if replacing == 'experiment' else ''}{replacing}={value}"
    with _hydra_ready():
        return compose(config_name="config", overrides=[added, *kept])
