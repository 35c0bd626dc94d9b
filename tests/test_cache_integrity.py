"""Cache entries carry their format in the key and a manifest of their files: a missing,
truncated or edited file is an error naming the file and the rebuild, never a silent change."""

import json
import shutil

import pytest

from command_line import run_command_line
from conftest import TINY_DATA, TINY_TRAIN, compose_config
from mts.core.errors import CacheDamaged
from mts.pipeline import dataset as dataset_stage
from mts.pipeline.dataset import dataset_fingerprint, ensure_dataset

DATAGEN = [*TINY_DATA, "+experiment=datagen"]


@pytest.fixture
def cache(tiny_dataset, tmp_path):
    """A copy of the session's tiny dataset entry in a cache of this test's own."""
    root = tmp_path / "cache"
    shutil.copytree(tiny_dataset, root / "datasets" / tiny_dataset.name)
    return root


def _cfg(cache, *extra):
    return compose_config([*DATAGEN, f"paths.cache_dir={cache}", *extra])


def _truncate(path):
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _edit_csv(path):
    path.write_text(path.read_text().replace("train", "val", 1))


@pytest.mark.parametrize("damage, name", [
    (_truncate, "images/00003.png"),
    (_edit_csv, "samples.csv"),
    (lambda p: p.unlink(), "trajectories.csv"),
    (lambda p: p.unlink(), "manifest.json"),
])
def test_a_damaged_dataset_is_refused_naming_the_file(cache, damage, name):
    entry = cache / "datasets" / dataset_fingerprint(_cfg(cache))
    assert ensure_dataset(_cfg(cache)) == (entry, True)  # whole: reused
    damage(entry / name)
    with pytest.raises(CacheDamaged) as caught:
        ensure_dataset(_cfg(cache))
    message = str(caught.value)
    assert name in message and str(entry) in message and "+experiment=datagen" in message and "\n" not in message


def test_the_command_line_reports_a_damaged_entry_in_one_line(cache, tmp_path):
    entry = cache / "datasets" / dataset_fingerprint(_cfg(cache))
    _edit_csv(entry / "samples.csv")
    result = run_command_line(tmp_path, [*DATAGEN, f"paths.cache_dir={cache}", f"hydra.run.dir={tmp_path}/run"])
    assert result.returncode == 3
    message = result.stderr.strip().splitlines()[-1]
    assert message.startswith("mts: cache entry") and "samples.csv" in message
    assert "Traceback" not in result.stderr


def test_an_entry_of_an_older_format_is_never_reused(cache, monkeypatch):
    key = dataset_fingerprint(_cfg(cache))
    monkeypatch.setattr(dataset_stage, "FORMAT_VERSION", dataset_stage.FORMAT_VERSION + 1)
    assert dataset_fingerprint(_cfg(cache)) != key  # the format is part of the key


def test_a_damaged_model_is_refused(tiny_dataset, tmp_path):
    from mts.pipeline.training import ensure_model

    cfg = compose_config([*TINY_DATA, *TINY_TRAIN, "+experiment=finetune", f"train.dataset_dir={tiny_dataset}",
                          f"paths.cache_dir={tmp_path}", "train.precision=32-true"])
    model, hit = ensure_model(cfg)
    assert not hit and ensure_model(cfg) == (model, True)
    manifest = json.loads((model / "manifest.json").read_text())["files"]
    assert {"checkpoints/best.ckpt", "csv/metrics.csv", "metrics.json"} <= set(manifest)
    _truncate(model / "checkpoints" / "best.ckpt")
    with pytest.raises(CacheDamaged, match="best.ckpt"):
        ensure_model(cfg)
