from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

from mts.experiments.__main__ import CONF_DIR
from mts.schema import RootConfig, validate_config

REPO = Path(__file__).resolve().parents[1]

# Small but real: 128 px images keep the renders cheap; the servo behaviour is scale-free.
TINY = ["camera.image_size=128", "progress=false"]


def compose_raw(overrides: list[str] | None = None):
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose(config_name="config", overrides=list(overrides or []))


def compose_config(overrides: list[str] | None = None) -> RootConfig:
    return validate_config(compose_raw(overrides))


@pytest.fixture(scope="session")
def table1() -> RootConfig:
    return compose_config()
