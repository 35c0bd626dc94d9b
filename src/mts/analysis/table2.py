"""Table 2: the fine-tuning hyperparameter search, gathered from a sweep folder's jobs.

Each job folder holds `result.json` (status, objective) and, when it trained, `metrics.json`;
the hyperparameters are read from the job's own resolved `.hydra/config.yaml`.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from mts.analysis.plotting import save_figure
from mts.analysis.markdown import markdown_table
from mts.core.files import write_csv, write_text
from mts.core.run_record import RESULT, read_record, read_result
from mts.paper_numbers import TABLE2_SELECTED as PAPER_SELECTED

HYPERPARAMETERS = ("epochs", "batch_size", "lr", "jitter_px")


def collect_trials(sweep_dir: Path) -> pd.DataFrame:
    rows = []
    for job in sorted(f.parent for f in sweep_dir.glob(f"*/{RESULT}")):
        result = read_result(job)
        train = read_record(job)[0].train
        row = {"job": job.name.split("_", 1)[0], "status": result["status"], **{h: train[h] for h in HYPERPARAMETERS}}
        metrics_file = job / "metrics.json"
        if result["status"] == "ok" and metrics_file.exists():
            metrics = json.loads(metrics_file.read_text())
            final, best = metrics["final"], metrics["best"]
            row.update(best_val_mse=best["val/mse"], best_epoch=best["epoch"], val_mse=final["val/mse"],
                       train_mse=final["train/mse"], median_cos=final["val/median_cos"],
                       **{k.replace("val/", ""): v for k, v in final.items() if k.startswith("val/r2")},
                       pretrained=metrics["pretrained"], precision=metrics["precision"], wall_s=metrics["wall_s"])
        else:
            row["error"] = result.get("error")
        rows.append(row)
    return pd.DataFrame(rows)


def write_table2(sweep_dir: Path) -> pd.DataFrame:
    trials = collect_trials(sweep_dir)
    if trials.empty:
        return trials
    if "best_val_mse" not in trials:
        trials["best_val_mse"] = float("nan")
    trials = trials.sort_values(["best_val_mse", "job"], na_position="last").reset_index(drop=True)
    trials.insert(0, "best", ["*" if i == 0 and trials.status[0] == "ok" else "" for i in range(len(trials))])
    write_csv(trials, sweep_dir / "table2.csv")
    paper = pd.DataFrame([{"best": "", "job": "paper (selected)", "status": "", **PAPER_SELECTED}])
    shown = ["best", "job", "status", *HYPERPARAMETERS, "best_val_mse", "val_mse", "train_mse", "median_cos"]
    shown += [c for c in ("r2_x", "r2_y", "r2_z", "pretrained", "precision") if c in trials]
    table = pd.concat([trials, paper], ignore_index=True).reindex(columns=shown)
    write_text("# Table 2: fine-tuning search (sorted by best validation MSE; * = best)\n\n"
               + markdown_table(table), sweep_dir / "table2.md")
    _plot(trials, sweep_dir)
    return trials


def _plot(trials: pd.DataFrame, sweep_dir: Path) -> None:
    ok = trials[trials.status == "ok"]
    fig, axes = plt.subplots(1, len(HYPERPARAMETERS), figsize=(4 * len(HYPERPARAMETERS), 3.4), sharey=True)
    for ax, name in zip(axes, HYPERPARAMETERS):
        ax.scatter(ok[name], ok.best_val_mse, color="tab:blue", label="trials")
        if len(ok):
            ax.scatter(ok[name].iloc[:1], ok.best_val_mse.iloc[:1], color="tab:red", marker="*", s=150, label="best")
        ax.axvline(PAPER_SELECTED[name], color="gray", linestyle="--", label="paper selected")
        ax.set_xlabel(name)
        if name == "lr":
            ax.set_xscale("log")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("best validation MSE")
    axes[0].set_yscale("log")
    axes[0].legend(fontsize=8)
    n_failed = int((trials.status != "ok").sum())
    fig.suptitle(f"Table 2 search: {len(ok)} trials" + (f", {n_failed} failed" if n_failed else ""))
    save_figure(fig, sweep_dir, "table2_search")
