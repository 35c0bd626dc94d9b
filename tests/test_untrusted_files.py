"""Files from others are data: a checkpoint never runs pickled code, and a file that is not a
checkpoint of this network is refused in one line."""

import os

import pytest
import torch

from command_line import run_command_line
from mts.core.errors import UserError
from mts.models.checkpoint import load_regressor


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
