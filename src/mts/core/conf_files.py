"""Where the Hydra YAML lives, the run's config search path, and which options exist (no other
dependencies).

The YAML ships inside the package (`mts/conf/`), so an installed copy finds it from any
folder; the repository's top-level `conf` is a link to it.
"""

from __future__ import annotations

import contextlib
from importlib import resources
from pathlib import Path
from typing import Any, Iterable, Iterator

CONF_DIR = Path(__file__).resolve().parents[1] / "conf"


def _register_resolvers() -> None:
    """The config's own interpolations, registered wherever a config is composed (every
    composition finds CONF_DIR here): `${mts.complement:x}` is 1 - x, so that a sweep over
    controller.w2 keeps eq. 1's w1 + w2 = 1 (conf/experiment/study_mobility.yaml)."""
    from omegaconf import OmegaConf

    if not OmegaConf.has_resolver("mts.complement"):
        OmegaConf.register_new_resolver("mts.complement", lambda x: 1.0 - float(x))


_register_resolvers()


def split_override(override: str) -> tuple[str, str]:
    """A command-line override's key and value: `+experiment=x` -> ("experiment", "x"),
    `~a.b` -> ("a.b", ""), `recipe=fast` -> ("recipe", "fast")."""
    key, _, value = override.partition("=")
    return key.lstrip("+~"), value


def available_options(group: str, extra_dirs: tuple[Path, ...] = ()) -> list[str]:
    """The options of a config group: the names of its YAML files, shipped or in `extra_dirs`
    (a --config-dir)."""
    return sorted({p.stem for folder in (CONF_DIR, *extra_dirs) for p in (Path(folder) / group).glob("*.yaml")})


def available_experiments(extra_dirs: tuple[Path, ...] = ()) -> list[str]:
    return available_options("experiment", extra_dirs)


@contextlib.contextmanager
def hydra_ready() -> Iterator[None]:
    """Inside the command line Hydra is set up already; elsewhere (tests, scripts) set it up here."""
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    if GlobalHydra.instance().is_initialized():
        yield
    else:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            yield


def experiment_runner(name: str, folders: Iterable[Path] = ()) -> str:
    """The runner class (`runner._target_`) an experiment file composes to, found on the shipped
    configs and `folders`; a composition error is a one-line ConfigError."""
    from hydra import compose
    from hydra.errors import HydraException

    from mts.core.checks import ConfigError

    try:
        with hydra_ready():
            overrides = [f"+experiment={name}", *searchpath_override(user_folders(list(folders)))]
            return str(compose(config_name="config", overrides=overrides).runner._target_)
    except HydraException as err:
        raise ConfigError(f"experiment {name!r} does not compose: {' '.join(str(err).split())[:300]}") from None


def search_path(config_sources: Iterable[Any] | None = None) -> list[Path]:
    """The config folders (which hold `method/`, `scene/`, `experiment/`...) in Hydra's order:
    the config sources of this run (the shipped configs, then its `--config-dir` and
    `hydra.searchpath`), else the shipped configs."""
    folders = []
    for source in config_sources or ():
        scheme, path = source["schema"], source["path"]
        if scheme == "file":
            folders.append(Path(path))
        elif scheme == "pkg" and path != "hydra.conf":
            try:
                folders.append(Path(str(resources.files(path))))
            except (ModuleNotFoundError, TypeError):
                continue
    return folders or [CONF_DIR]


def config_folders(cfg: Any) -> list[Path]:
    """The search path a composed config was made on: its hydra node's config sources where it has
    them (the command line's check), else the Hydra run in progress's (running_search_path)."""
    from omegaconf import OmegaConf

    sources = OmegaConf.select(cfg, "hydra.runtime.config_sources") if "hydra" in cfg else None
    return search_path(OmegaConf.to_container(sources)) if sources is not None else running_search_path()


def running_search_path() -> list[Path]:
    """The search path of the Hydra run in progress, or the shipped configs outside one."""
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return [CONF_DIR]
    return search_path(HydraConfig.get().runtime.config_sources)


def user_folders(folders: list[Path]) -> list[Path]:
    """The folders of a search path besides the shipped configs (a --config-dir, hydra.searchpath),
    resolved."""
    shipped = CONF_DIR.resolve()
    return [folder for folder in (Path(f).resolve() for f in folders) if folder != shipped]


def searchpath_override(folders: list[Path]) -> list[str]:
    """The `hydra.searchpath=[...]` override that puts `folders` on a composition's search path
    (none for none), each quoted for Hydra's grammar (a folder may hold spaces, commas, quotes)."""
    if not folders:
        return []
    quoted = ("'" + f"file://{Path(f).absolute()}".replace("\\", "\\\\").replace("'", "\\'") + "'" for f in folders)
    return [f"hydra.searchpath=[{','.join(quoted)}]"]

