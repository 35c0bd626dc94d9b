"""A plain (not editable) install runs the main command from any folder: the YAML ships inside."""

import subprocess
import sys

import pandas as pd

from conftest import REPO


def test_installed_copy_runs_from_an_unrelated_folder(tmp_path):
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                    "--target", str(target), str(REPO)], check=True, capture_output=True)
    assert (target / "mts" / "conf" / "config.yaml").is_file()
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {"PYTHONPATH": str(target), "PATH": "/usr/bin:/bin"}
    where = subprocess.run([sys.executable, "-c", "import mts; print(mts.__file__)"], cwd=work, env=env,
                           capture_output=True, text=True, check=True)
    assert where.stdout.startswith(str(target))  # the installed copy, not the checkout
    result = subprocess.run([sys.executable, "-m", "mts.experiments", "+experiment=baseline_3dmts",
                             "trials.n_trials=1", "camera.image_size=96", "progress=false"],
                            cwd=work, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    (run,) = (work / "outputs" / "baseline_3dmts").iterdir()
    assert len(pd.read_csv(run / "trials.csv")) == 1
