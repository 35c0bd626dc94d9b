"""Bad input: one clear line naming the key, a non-zero exit, and nothing written."""

import pytest

from command_line import run_command_line
from conftest import REPO, compose_config
from mts.config.schema import ConfigError


def _cli(tmp_path, *overrides):
    return run_command_line(tmp_path, list(overrides))


@pytest.mark.parametrize("override, key", [
    ("camera.radius=-0.07", "camera.radius"),
    ("controller.w1=0.6", "controller.w2"),  # w1 + w2 != 1
    ("camera.image_size=16", "camera.image_size"),
    ("scene.leaf.vertical_offset=[0.06,-0.06]", "scene.leaf.vertical_offset"),
    ("camera.radius=wide", "camera.radius"),  # wrong type
    ("+scene.fruit.colour=[1,0,0]", "scene.fruit.colour"),  # unknown key
    ("trials.n_trials=0", "trials.n_trials"),
    ("evaluation.workers=-1", "evaluation.workers"),
])
def test_bad_value_fails_in_one_line_and_writes_nothing(tmp_path, override, key):
    result = _cli(tmp_path, "+experiment=baseline_3dmts", override)
    assert result.returncode == 2, result.stderr
    message = result.stderr.strip()
    assert "\n" not in message, message
    assert key in message and message.startswith("mts: config error:")
    assert list(tmp_path.iterdir()) == []  # no outputs/ folder, no log


def test_unknown_experiment_lists_the_known_ones(tmp_path):
    result = _cli(tmp_path, "+experiment=nope")
    assert result.returncode == 2
    assert "Could not find 'experiment/nope'" in result.stderr and "baseline_3dmts" in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_in_process_validation_names_the_key():
    with pytest.raises(ConfigError, match=r"^trials\.max_occlusion"):
        compose_config(["trials.min_occlusion=0.5", "trials.max_occlusion=0.4"])


def test_every_experiment_file_composes_and_validates():
    from mts.pipeline.method_files import load_methods

    for path in sorted((REPO / "conf" / "experiment").glob("*.yaml")):
        cfg = compose_config([f"+experiment={path.stem}"])
        load_methods(cfg)  # and its methods are well formed


def test_ci_runs_the_readme_test_command():
    readme_commands = [line for line in (REPO / "README.md").read_text().splitlines()[:6]
                       if line.startswith("python3 -m venv")]
    assert len(readme_commands) == 2
    assert readme_commands[1] in (REPO / ".ci" / "run").read_text()
