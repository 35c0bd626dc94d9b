"""A multirun's jobs gathered into one table and one figure: `sweep.csv`, `sweep.md` and
`sweep.png/.pdf` in the sweep folder.

A job folder gives its overrides (`.hydra/overrides.yaml`), its outcome (`result.json`: status,
error, wall time), its task's figures (`summary.json`, flattened to dotted keys) and, where it
ran trials, their means with 95 % bootstrap intervals (`trial_figures`), and, for a series, its
model's training figures (`model.json`, as `model.*`) and stage times (`stages.json`, as
`stages.*`). A job without
`result.json` (killed, or still running) is a row with status `missing`. The swept keys are the
overrides whose values differ between jobs.
"""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd
import yaml

from mts.analysis.markdown import markdown_table
from mts.analysis.plotting import save_figure
from mts.analysis.trial_figures import trial_figures
from mts.core.conf_files import split_override
from mts.core.files import write_csv, write_text
from mts.core.run_record import read_result

OUTCOME = ("job", "status", "wall_s", "error")
log = logging.getLogger(__name__)


def flatten(tree: dict, prefix: str = "") -> dict[str, object]:
    """Leaves of a nested dict under dotted keys (lists and None kept as text)."""
    out: dict[str, object] = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, f"{name}."))
        elif isinstance(value, (int, float, str, bool)):
            out[name] = value
        else:
            out[name] = json.dumps(value)
    return out


def _value(text: str) -> object:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def job_folders(sweep_dir: Path) -> list[Path]:
    folders = [p.parent.parent for p in sweep_dir.glob("*/.hydra/overrides.yaml")]
    return sorted(folders, key=lambda p: (int(p.name.split("_", 1)[0]) if p.name.split("_", 1)[0].isdigit()
                                          else math.inf, p.name))


def job_row(job: Path) -> tuple[dict, dict]:
    """(overrides, the rest of the row) of one job folder."""
    overrides = {}
    for line in yaml.safe_load((job / ".hydra" / "overrides.yaml").read_text()) or []:
        key, value = split_override(line)
        overrides[key] = _value(value)
    row: dict[str, object] = {"job": job.name.split("_", 1)[0]}
    result = read_result(job)
    if result is not None:
        row.update(status=result["status"], wall_s=result.get("wall_s"), error=result.get("error"),
                   objective=result.get("objective"))
    else:
        row.update(status="missing", error="no result.json: the job was killed or is still running")
    if row["status"] == "ok":
        for name, prefix in (("summary.json", ""), ("model.json", "model."), ("stages.json", "stages.")):
            if (job / name).exists():
                row.update(flatten(json.loads((job / name).read_text()), prefix))
        row.update(trial_figures(job))
    return overrides, row


def gather(sweep_dir: Path) -> tuple[pd.DataFrame, list[str]]:
    """One row per job, and the swept keys."""
    pairs = [job_row(job) for job in job_folders(sweep_dir)]
    keys: list[str] = []
    for overrides, _ in pairs:
        keys += [k for k in overrides if k not in keys]
    swept = [k for k in keys if len({json.dumps(o.get(k), sort_keys=True) for o, _ in pairs}) > 1] or keys
    rows = [{**{k: o.get(k) for k in swept}, **row} for o, row in pairs]
    frame = pd.DataFrame(rows)
    first = [c for c in (*swept, *OUTCOME) if c in frame]
    return frame[first + [c for c in frame if c not in first]], swept


def with_interval(frame: pd.DataFrame, metric: str) -> pd.Series:
    """`mean [low, high]` where the metric has an interval, the value otherwise."""
    if f"{metric}.lo" not in frame:
        return frame[metric]
    return pd.Series([f"{m:.4g} [{lo:.4g}, {hi:.4g}]" if pd.notna(m) else "" for m, lo, hi in
                      zip(frame[metric], frame[f"{metric}.lo"], frame[f"{metric}.hi"])], index=frame.index)


def sweep_markdown(frame: pd.DataFrame, swept: list[str], metrics: list[str], title: str) -> str:
    shown = frame[[c for c in (*swept, "status", "wall_s") if c in frame]].copy()
    for metric in metrics:
        if metric in frame:
            shown[metric] = with_interval(frame, metric)
    failed = frame[frame.status != "ok"]
    notes = "".join(f"- job {j}: {e}\n" for j, e in zip(failed.job, failed.error))
    return (f"# {title}\n\nMeans with 95 % bootstrap intervals over trials where given.\n\n"
            + markdown_table(shown) + ("\n\nFailed jobs:\n\n" + notes if notes else ""))


def draw_sweep_figure(frame: pd.DataFrame, swept: list[str], metrics: list[str], x: str, out_dir: Path,
                      title: str) -> list[Path]:
    done = frame[frame.status == "ok"]
    metrics = [m for m in metrics if m in done] or ["wall_s"]
    fig, axes = plt.subplots(len(metrics), 1, figsize=(6.5, 2.3 * len(metrics) + 0.6), squeeze=False)
    others = [k for k in swept if k != x]
    # grouped by the values' text: a swept list (evaluation.start_offset) is not hashable, and a
    # legend shows the text anyway
    groups = done.groupby([done[k].astype(str) for k in others], sort=False) if others else [((), done)]
    numeric = pd.api.types.is_numeric_dtype(done[x]) if x in done else False
    ticks = list(dict.fromkeys(done[x].astype(str))) if x in done else []
    for ax, metric in zip(axes[:, 0], metrics):
        for label, rows in groups:
            xs = rows[x] if numeric else [ticks.index(str(v)) for v in rows[x]]
            ys = rows[metric].astype(float)
            err = None
            if f"{metric}.lo" in rows:
                err = [ys - rows[f"{metric}.lo"].astype(float), rows[f"{metric}.hi"].astype(float) - ys]
            name = ", ".join(f"{k}={v}" for k, v in zip(others, label if isinstance(label, tuple) else (label,)))
            ax.errorbar(xs, ys, yerr=err, marker="o", capsize=3, lw=1.2, label=name or None)
        ax.set_ylabel(metric, fontsize=8)
        ax.grid(alpha=0.3)
        if not numeric:
            ax.set_xticks(range(len(ticks)), ticks, fontsize=7 if max(map(len, ticks), default=0) > 8 else None)
        if others:
            ax.legend(fontsize=7)
    axes[-1, 0].set_xlabel(x)
    axes[0, 0].set_title(title, fontsize=10)
    fig.tight_layout()
    return save_figure(fig, out_dir, "sweep")


def write_sweep(sweep_dir: Path, metrics: list[str] = (), x: str | None = None, title: str = "Sweep") -> pd.DataFrame:
    frame, swept = gather(sweep_dir)
    if frame.empty:
        return frame
    metrics = list(metrics) or ["objective"]
    write_csv(frame, sweep_dir / "sweep.csv")
    write_text(sweep_markdown(frame, swept, metrics, title) + "\n", sweep_dir / "sweep.md")
    draw_sweep_figure(frame, swept, metrics, figure_x(x, swept), sweep_dir, title)
    return frame


def figure_x(wanted: str | None, swept: list[str]) -> str:
    """The figure's x key: the one asked for where it varies in this sweep, else the first key
    that does (a study narrowed to one value of its x key still gets its figure), else the job."""
    if wanted in swept:
        return wanted
    x = swept[0] if swept else "job"
    if wanted:
        log.info("sweep figure drawn against %s: %s does not vary in this sweep", x, wanted)
    return x
