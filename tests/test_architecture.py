"""The package's shape: layers point one way (import-linter), and the code passes ruff (line
length and a complexity bound; the rule set is in pyproject.toml)."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

from conftest import REPO


def _tool(name: str) -> str:
    path = shutil.which(name, path=str(Path(sys.executable).parent))
    assert path, f"{name} is installed with the dev extra"
    return path


def test_import_contracts_hold():
    result = subprocess.run([_tool("lint-imports")], cwd=REPO, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-3000:]
    assert "0 broken" in result.stdout


def test_ruff_passes():
    result = subprocess.run([_tool("ruff"), "check", "src", "tests", "examples"], cwd=REPO, capture_output=True,
                            text=True)
    assert result.returncode == 0, result.stdout[-3000:]


COUNTING = '''
import os
if os.environ.get("MTS_COUNTS"):
    import functools

    with open(os.environ["MTS_COUNTS"], "a") as log:
        log.write(f"{os.getpid()} start\\n")

    def _counted(event, fn):
        @functools.wraps(fn)
        def wrapper(*args, **kwargs):
            with open(os.environ["MTS_COUNTS"], "a") as log:
                log.write(f"{os.getpid()} {event}\\n")
            return fn(*args, **kwargs)
        return wrapper

    from hydra._internal.hydra import Hydra
    import mts.pipeline.method_files as methods
    from mts.config.schema import RootConfig

    # Hydra's main composes once more in get_mode, to read hydra.mode before it runs: Hydra's own.
    reading_mode = []
    get_mode = Hydra.get_mode
    compose_config = _counted("compose", Hydra.compose_config)

    def _get_mode(self, *args, **kwargs):
        reading_mode.append(True)
        try:
            return get_mode(self, *args, **kwargs)
        finally:
            reading_mode.pop()

    def _compose_config(self, *args, **kwargs):
        return (Hydra.__dict__["_uncounted"] if reading_mode else compose_config)(self, *args, **kwargs)

    Hydra._uncounted = Hydra.compose_config
    Hydra.get_mode = _get_mode
    Hydra.compose_config = _compose_config
    RootConfig.check = _counted("validate", RootConfig.check)
    methods.read_method = _counted("load_method", methods.read_method)
'''


def test_a_run_composes_validates_and_loads_its_methods_once_and_its_workers_never(tmp_path):
    """One `+experiment=smoke` run with two trial workers (and its data and training processes):
    the parent composes the config once, validates it once and loads each method once; every
    other process builds from the run's record without composing or validating. (Hydra's main
    composes once more, inside Hydra, to read hydra.mode; that one is not counted.)"""
    from collections import Counter

    (tmp_path / "site").mkdir()
    (tmp_path / "site" / "sitecustomize.py").write_text(COUNTING)
    counts = tmp_path / "counts.txt"
    env = {**os.environ, "MTS_COUNTS": str(counts),
           "PYTHONPATH": os.pathsep.join([str(tmp_path / "site"), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen([sys.executable, "-m", "mts.experiments", "+experiment=smoke", "evaluation.workers=2",
                             "dataset.workers=2", f"paths.cache_dir={tmp_path / 'cache'}",
                             f"hydra.run.dir={tmp_path / 'run'}"], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    _, err = proc.communicate(timeout=900)
    assert proc.returncode == 0, err[-3000:]
    events = [line.split() for line in counts.read_text().splitlines()]
    parent = Counter(event for pid, event in events if int(pid) == proc.pid)
    others = Counter(event for pid, event in events if int(pid) != proc.pid)
    assert parent == {"start": 1, "compose": 1, "validate": 1, "load_method": 2}, parent  # 3dmts, deep_3dmts
    assert others == {"start": others["start"]} and others["start"] >= 5, others  # 2 + 2 workers, the training
    assert len(list((tmp_path / "run" / "start_images").glob("*.png"))) == 2  # the trials ran


RUNTIME_CHECK = '''
import sys
from hydra import compose, initialize_config_dir
from mts.core.conf_files import CONF_DIR, available_experiments
from mts.config.schema import validate_config

with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
    for name in available_experiments():
        validate_config(compose(config_name="config", overrides=[f"+experiment={name}"], return_hydra_config=True))
higher = ("mts.experiments", "mts.cli", "mts.pipeline", "mts.analysis", "mts.models", "mts.sim", "mts.control",
          "mts.vision", "pybullet", "torch", "lightning", "cv2")
print(sorted(m for m in sys.modules if m.split(".")[0] in higher or m.rsplit(".", 1)[0] in higher
             or any(m.startswith(h + ".") for h in higher)))
'''


def test_validating_every_shipped_experiment_imports_no_higher_layer():
    """The config is data at run time too: validate_config builds none of the objects a config
    names (scenes, target rules, executors, renderer backends, methods), so it imports none."""
    result = subprocess.run([sys.executable, "-c", RUNTIME_CHECK], cwd=REPO, capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    assert result.stdout.strip() == "[]", result.stdout
