"""Files from others are data: a checkpoint or ImageNet weights never run pickled code, and a
file that is not what it claims (a checkpoint of this network, ResNet18's weights, a dataset
folder's dataset.json and samples.csv) is refused in one line naming the field or the line.
The command-line rows of these refusals are in test_bad_input.py."""

import os
import re
from pathlib import Path

import pandas as pd
import pytest
import torch
from torchvision.models import resnet18

from command_line import run_command_line
from mts.core.errors import UserError
from mts.models.checkpoint import load_imagenet_weights, load_regressor
from mts.models.data import read_samples
from mts.models.network import GradientRegressor
from mts.pipeline.dataset_meta import read_dataset_meta


class _CreatesAFile:
    def __init__(self, path):
        self.path = path

    def __reduce__(self):
        return (os.system, (f"touch {self.path}",))


def test_a_checkpoint_with_a_pickle_payload_is_refused_without_running_it(tmp_path):
    marker = tmp_path / "payload_ran"
    bad = tmp_path / "evil.ckpt"
    torch.save({"hyper_parameters": {"run_config": _CreatesAFile(marker)}, "state_dict": {}}, bad)
    with pytest.raises(UserError, match="not a Deep-3DMTS checkpoint"):
        load_regressor(bad)
    assert not marker.exists()


@pytest.mark.parametrize("content", [b"", b"not a checkpoint at all", b"PK\x03\x04truncated zip"])
def test_a_file_that_is_not_a_checkpoint_fails_in_one_line(tmp_path, content):
    bad = tmp_path / "model.ckpt"
    bad.write_bytes(content)
    result = run_command_line(tmp_path, ["+experiment=table3_series1", f"evaluation.checkpoint={bad}",
                                         f"paths.cache_dir={tmp_path}/cache", f"hydra.run.dir={tmp_path}/run",
                                         "progress=false"])
    assert result.returncode == 1
    assert "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines()[-1].startswith(f"mts: {bad} is not a Deep-3DMTS checkpoint")


def test_imagenet_weights_with_a_pickle_payload_are_refused_without_running_it(tmp_path):
    marker = tmp_path / "payload_ran"
    bad = tmp_path / "resnet18-f37072fd.pth"
    torch.save({"conv1.weight": _CreatesAFile(marker)}, bad)
    with pytest.raises(UserError, match="is not torchvision's ResNet18 ImageNet weights"):
        load_imagenet_weights(GradientRegressor(), bad)
    assert not marker.exists()


@pytest.mark.parametrize("content, fragment", [
    ("[1, 2]", "content='list' is invalid: must be a JSON object"),
    ('{"scene_seeds": [1]}', "fingerprint=None is invalid: must be one folder name"),
    ('{"fingerprint": "../x", "scene_seeds": [1]}', "fingerprint='../x' is invalid: must be one folder name"),
    ('{"fingerprint": "abc"}', "scene_seeds=None is invalid: must be a non-empty list of integers"),
    ('{"fingerprint": "abc", "scene_seeds": []}', "scene_seeds=[] is invalid: must be a non-empty list of integers"),
    ('{"fingerprint": "abc", "scene_seeds": [1, true]}', "scene_seeds=True is invalid: must be an integer"),
    ('{"fingerprint": "abc", "scene_seeds": [1], "config": []}', "config=[] is invalid: must be a JSON object"),
    ('{"fingerprint": "abc", "scene_seeds": [1], "config": {"camera": 60}}', "config.camera=60 is invalid"),
    ('{"fingerprint": "abc", "scene_seeds": [1], "config": {"camera": {"fov_deg": "60"}}}',
     "config.camera.fov_deg='60' is invalid: must be a number in [1, 170]"),
    ('{"fingerprint": "abc", "scene_seeds": [1], "config": {"controller": {"orientation_gain": 3}}}',
     "config.controller.orientation_gain=3 is invalid: must lie in [0, 1]"),
])
def test_a_dataset_json_with_fields_training_cannot_use_is_refused_naming_the_field(tmp_path, content, fragment):
    (tmp_path / "dataset.json").write_text(content)
    with pytest.raises(UserError, match=re.escape(f"{tmp_path}: dataset.json's {fragment}")):
        read_dataset_meta(tmp_path)
    (tmp_path / "dataset.json").write_text('{"fingerprint": "abc", "scene_seeds": [3, 1], "config": '
                                           '{"camera": {"fov_deg": 60}, "controller": {"orientation_gain": 0.5}}}')
    assert read_dataset_meta(tmp_path)["scene_seeds"] == [3, 1]


SAMPLE_COLUMNS = ("split", "image", "grad_x", "grad_y", "grad_z")


def _write_samples(folder: Path, rows: list[list[str]]) -> Path:
    path = folder / "samples.csv"
    path.write_text("\n".join([",".join(SAMPLE_COLUMNS), *(",".join(row) for row in rows)]) + "\n")
    return path


@pytest.mark.parametrize("edit, fragment", [
    (lambda rows: rows[1].__setitem__(3, "-inf"), "grad_y on line 3 is '-inf', not a finite number"),
    (lambda rows: rows[0].__setitem__(2, ""), "grad_x on line 2 is empty or NA, not a finite number"),
    (lambda rows: rows[1].__setitem__(2, "null"), "grad_x on line 3 is empty or NA, not a finite number"),
    (lambda rows: [row.__setitem__(4, "True") for row in rows], "grad_z on line 2 is 'True', not a finite number"),
    (lambda rows: rows[0].__setitem__(1, "/elsewhere/00000.png"),
     "image on line 2 is '/elsewhere/00000.png', not a path inside"),
    (lambda rows: rows[1].__setitem__(1, "../other/00001.png"),
     "image on line 3 is '../other/00001.png', not a path inside"),
    (lambda rows: rows[1].__setitem__(1, ""), "image on line 3 is empty or NA, not a path inside"),
    (lambda rows: rows[1].__setitem__(1, "linked/00001.png"),
     "image on line 3 is 'linked/00001.png', not a path inside"),
    (lambda rows: rows[1].__setitem__(1, "loop/00001.png"), "image on line 3 is 'loop/00001.png', not a path inside"),
    (lambda rows: rows[1].__setitem__(0, "train"), "has no val rows: it needs both splits"),
    (lambda rows: rows.extend([["", "images/00002.png", "1", "1", "1"], ["test", "images/00003.png", "1", "1", "1"]]),
     "split must be 'train' or 'val', found ['nan', 'test']"),
])
def test_samples_training_cannot_use_are_refused_naming_the_line(tmp_path, edit, fragment):
    (tmp_path / "linked").symlink_to(tmp_path.parent)  # a folder outside, through a link
    (tmp_path / "loop").symlink_to(tmp_path / "loop")  # a link to itself
    rows = [["train", "images/00000.png", "0.5", "1", "-2"], ["val", "images/00001.png", "0.25", "3", "4"]]
    edit(rows)
    with pytest.raises(UserError, match=re.escape(fragment)):
        read_samples(_write_samples(tmp_path, rows), SAMPLE_COLUMNS)


def test_valid_samples_read_as_pandas_reads_them(tmp_path):
    """The checks change no value: what training reads is bit for bit what pandas reads."""
    rows = [["train", "images/00000.png", "0.1", "1e-17", "-2"], ["val", "images/../images/00001.png", "3.3", "4", "5"]]
    path = _write_samples(tmp_path, rows)
    pd.testing.assert_frame_equal(read_samples(path, SAMPLE_COLUMNS), pd.read_csv(path), check_exact=True)


def test_weights_of_another_network_are_refused_before_any_tensor_is_copied():
    net = GradientRegressor()
    before = {k: v.clone() for k, v in net.state_dict().items()}
    short = {k: torch.ones_like(v) for k, v in resnet18(weights=None).state_dict().items()
             if not k.startswith("layer4.")}
    with pytest.raises(ValueError, match="25 tensor"):
        net.load_imagenet(short)
    assert all(torch.equal(before[k], v) for k, v in net.state_dict().items())


def _checkpoint(path: Path, **run_config_changes) -> Path:
    """A checkpoint as training writes it (an untrained network), with its stored run config changed."""
    run_config = {"model": {"n_outputs": 3, "pretrained": "auto", "weights_path": None, "input_size": 64},
                  "train": {}, "dataset_fingerprint": "0123abcd", "dataset_scene_seeds": [7, 8],
                  "training_data": {"trajectories": 2, "train": 10, "val": 4, "beyond_best_view": [0.01]},
                  "precision": "32-true", "pretrained": False, "weights_file": None}
    for key, value in run_config_changes.items():
        group, _, field = key.partition("__")
        if field:
            run_config[group] = {**run_config[group], field: value}
        elif value is None:
            del run_config[group]
        else:
            run_config[group] = value
    state = {f"net.{k}": v for k, v in GradientRegressor(run_config["model"]["n_outputs"]).state_dict().items()} \
        if type(run_config["model"]["n_outputs"]) is int else {}
    torch.save({"hyper_parameters": {"run_config": run_config}, "state_dict": state}, path)
    return path


@pytest.mark.parametrize("changes, reason", [
    ({"model__input_size": "big"}, "model.input_size='big' is invalid: must be an integer in [32, 1024]"),
    ({"model__input_size": 5000}, "model.input_size=5000 is invalid: must lie in [32, 1024]"),
    ({"model__n_outputs": 9}, "model.n_outputs=9 is invalid: must lie in [1, 6]"),
    ({"precision": 16}, "precision=16 is invalid: must be bf16-mixed or 32-true"),
    ({"dataset_fingerprint": "../../elsewhere"},
     "dataset_fingerprint='../../elsewhere' is invalid: must be one folder name"),
    ({"dataset_fingerprint": ".0123abcd.partial"},
     "dataset_fingerprint='.0123abcd.partial' is invalid: must be one folder name"),
    ({"model__input_size": 224.0}, "model.input_size=224.0 is invalid: must be an integer in [32, 1024]"),
    ({"dataset_scene_seeds": "1-50"}, "dataset_scene_seeds='1-50' is invalid: must be a non-empty list of integers"),
    ({"dataset_scene_seeds": []}, "dataset_scene_seeds=[] is invalid"),
    ({"dataset_scene_seeds": [1, 2.5]}, "dataset_scene_seeds=2.5 is invalid"),
    ({"dataset_fingerprint": None}, "it has no 'dataset_fingerprint'"),
    ({"training_data": [10, 4]}, "training_data=[10, 4] is invalid: must be a JSON object"),
    ({"training_data__train": -1}, "training_data.train=-1 is invalid"),
    ({"training_data__val": "4"}, "training_data.val='4' is invalid"),
    ({"training_data__beyond_best_view": "far"}, "training_data.beyond_best_view='far' is invalid"),
])
def test_a_checkpoint_whose_stored_config_is_off_is_refused_naming_the_field(tmp_path, changes, reason):
    with pytest.raises(UserError, match=re.escape(f"this version can load ({reason}")):
        load_regressor(_checkpoint(tmp_path / "model.ckpt", **changes))
    net, run_config = load_regressor(_checkpoint(tmp_path / "intact.ckpt"))
    assert run_config["dataset_scene_seeds"] == [7, 8] and net.backbone.fc.out_features == 3

