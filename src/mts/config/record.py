"""What ran, in the run's own folder: `.hydra/config.yaml` (the composed config) and
`.hydra/overrides.yaml` (the command line's overrides that composed it). Hydra writes them for
the run it starts; `write_record` writes them for a sub-run composed inside a run (each series
of `+experiment=paper`, each recipe's pipeline of `+experiment=bench`). A record is all a rerun
(`python -m mts.experiments.record`) or a remote trial worker needs, with the run's
`methods.yaml` and `prepared/` (mts.pipeline.methods)."""

from __future__ import annotations

from pathlib import Path

import yaml
from omegaconf import DictConfig, OmegaConf

from mts.core.errors import UserError
from mts.core.files import write_text

RECORD = ".hydra"


def write_record(cfg: DictConfig, overrides: list[str], folder: Path) -> None:
    """Record a sub-run's config as Hydra records a run's: unresolved, without the hydra node."""
    (folder / RECORD).mkdir(parents=True, exist_ok=True)
    plain = OmegaConf.masked_copy(cfg, [k for k in cfg if k != "hydra"]) if "hydra" in cfg else cfg
    write_text(OmegaConf.to_yaml(plain), folder / RECORD / "config.yaml")
    write_text(yaml.safe_dump(list(overrides), default_flow_style=False), folder / RECORD / "overrides.yaml")


def read_record(folder: Path) -> tuple[DictConfig, list[str]]:
    config, overrides = folder / RECORD / "config.yaml", folder / RECORD / "overrides.yaml"
    if not config.is_file():
        raise UserError(f"{folder} holds no run record ({RECORD}/config.yaml)")
    try:
        cfg = OmegaConf.load(config)
        listed = yaml.safe_load(overrides.read_text()) if overrides.is_file() else []
    except (yaml.YAMLError, ValueError) as err:
        raise UserError(f"{config}: not a run record ({str(err).splitlines()[0]})") from None
    if not isinstance(cfg, DictConfig) or not isinstance(listed, list):
        raise UserError(f"{config}: not a run record (a mapping of config keys and a list of overrides)")
    return cfg, [str(o) for o in listed]
