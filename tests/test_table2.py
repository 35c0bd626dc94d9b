"""The Table 2 search: a real optuna sweep in miniature, and failed trials kept in the table."""

import json
import math
import subprocess
import sys

import pandas as pd
from omegaconf import OmegaConf

from conftest import compose_raw
from mts.analysis.table2 import write_table2
from mts.cli.app import run_job
from mts.experiments.run import run


def test_optuna_search_writes_one_row_per_trial(tmp_path):
    sweep = tmp_path / "sweep"
    result = subprocess.run([sys.executable, "-m", "mts.experiments", "+experiment=table2_smoke",
                             f"paths.cache_dir={tmp_path}/cache", f"hydra.sweep.dir={sweep}"],
                            cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stderr[-3000:]
    table = pd.read_csv(sweep / "table2.csv")
    assert len(table) == 3 and (table.status == "ok").all()
    assert table.best_val_mse.is_monotonic_increasing and table.best.iloc[0] == "*"
    assert table.epochs.between(1, 2).all() and table.batch_size.between(4, 8).all()
    assert "paper (selected)" in (sweep / "table2.md").read_text()
    assert (sweep / "table2_search.png").stat().st_size > 0


def test_a_failed_trial_is_recorded_and_kept(tmp_path):
    sweep = tmp_path / "sweep"
    bad = sweep / "1_train.lr=2.0"
    cfg = compose_raw(["+experiment=finetune", "train.lr=2.0", f"paths.cache_dir={tmp_path}/cache"])
    assert math.isnan(run_job(run, cfg, bad, ["train.lr=2.0"], multirun=True))  # failed, not raised
    assert json.loads((bad / "result.json").read_text())["status"] == "failed"
    (bad / ".hydra").mkdir()
    OmegaConf.save(cfg, bad / ".hydra" / "config.yaml")
    ok = sweep / "0_train.lr=1e-5"
    (ok / ".hydra").mkdir(parents=True)
    OmegaConf.save(compose_raw(["+experiment=finetune"]), ok / ".hydra" / "config.yaml")
    (ok / "result.json").write_text(json.dumps({"status": "ok", "objective": 1.5, "error": None}))
    (ok / "metrics.json").write_text(json.dumps({
        "final": {"train/mse": 0.5, "val/mse": 1.6, "val/median_cos": 0.95, "val/r2_x": 0.8},
        "best": {"epoch": 40, "val/mse": 1.5}, "pretrained": False, "precision": "bf16-mixed", "wall_s": 9.0}))
    table = write_table2(sweep)
    assert list(table.status) == ["ok", "failed"] and table.best.tolist() == ["*", ""]
    assert "lr" in (sweep / "table2.md").read_text()
