"""The configs a bench runs besides its own: each recipe's table3_series2 run and each of
bench.scenes, composed from the command line's overrides and checked before the first pipeline."""

from __future__ import annotations

import tempfile
from pathlib import Path

from mts.config.schema import RootConfig


def check_sub_runs(cfg: RootConfig, overrides: list[str]) -> dict[tuple[str, str], RootConfig]:
    """Each recipe's series config (its methods and bench.methods too), each of bench.scenes and
    bench.robots, composed and checked as the bench will run them, so that a bad one is one line
    before the first pipeline instead of after it; returns the scenes' and robots' configs, each
    under (group, name)."""
    from hydra.errors import HydraException

    from mts.config.schema import ConfigError
    from mts.experiments.compose import compose_config, compose_overrides
    from mts.pipeline.components import validated
    from mts.pipeline.method_files import load_methods

    unused_cache = Path(tempfile.gettempdir()) / "mts-bench-check" / "cache"  # never created
    try:
        for name in cfg.bench.recipes:
            recipe = validated(compose_overrides(recipe_overrides(name, overrides, unused_cache)))
            for key in ("evaluation.methods", "bench.methods"):
                load_methods(recipe, key)
        return {**{("scene", name): c for name, c in scene_configs(cfg, overrides).items()},
                **{("robot", name): validated(compose_config(overrides, "robot", name)) for name in cfg.bench.robots}}
    except HydraException as err:
        raise ConfigError(f"bench: {' '.join(str(err).split())[:300]}") from None


def scene_configs(cfg: RootConfig, overrides: list[str]) -> dict[str, RootConfig]:
    """Each scene of `bench.scenes`: this command line with `scene=` set to it."""
    from mts.experiments.compose import compose_config
    from mts.pipeline.components import validated

    return {name: validated(compose_config(overrides, "scene", name)) for name in cfg.bench.scenes}


def recipe_overrides(name: str, overrides: list[str], cache: Path) -> list[str]:
    """A recipe's pipeline run: the command line with that recipe, as a series, quiet, in `cache`."""
    from mts.experiments.compose import changed_overrides

    return changed_overrides(overrides, {"recipe": name, "runner": "series", "progress": "false",
                                         "paths.cache_dir": str(cache)})
