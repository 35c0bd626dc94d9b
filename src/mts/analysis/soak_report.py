"""The soak's report, rebuilt from soak.csv and the methods' labels: its targets as numbers,
soak.md and the soak figure (resident memory, file descriptors, pybullet clients and step time
against episode)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from mts.analysis.markdown import markdown_table
from mts.analysis.plotting import save_figure
from mts.core.files import write_text

MEMORY_GROWTH_MAX_PCT = 5.0
STEP_DRIFT_MAX_PCT = 10.0


def soak_summary(soak: pd.DataFrame, warmup: int, window: int, methods: list[str]) -> dict:
    """Growth after the warm-up: memory in percent of its value after episode `warmup`, file
    descriptors and clients in counts; step-time drift as the last `window` episodes' median
    against the `window` episodes after the warm-up, per method."""
    settled = soak.iloc[warmup - 1:]
    base = settled.iloc[0]
    drift = {}
    for method in methods:
        column = soak[f"{method}_step_ms"]
        early = column.iloc[warmup:warmup + window].median()
        drift[method] = float(100 * (column.iloc[-window:].median() / early - 1))
    counts = {name: {"after_first": int(soak[name].iloc[0]), "after_warmup": int(base[name]),
                     "max_after_warmup": int(settled[name].max()), "last": int(soak[name].iloc[-1])}
              for name in ("open_fds", "pybullet_clients")}
    growth = float(100 * (settled.rss_mb.max() / base.rss_mb - 1))
    return {
        "episodes": int(len(soak)), "warmup": warmup, "window": window,
        "rss_mb": {"after_first": float(soak.rss_mb.iloc[0]), "after_warmup": float(base.rss_mb),
                   "max_after_warmup": float(settled.rss_mb.max()), "last": float(soak.rss_mb.iloc[-1])},
        "memory_growth_pct": growth,
        "open_fds": counts["open_fds"], "pybullet_clients": counts["pybullet_clients"],
        "step_time_drift_pct": drift,
        "targets_met": {
            "memory_growth_le_5pct": growth <= MEMORY_GROWTH_MAX_PCT,
            "open_fds_flat": counts["open_fds"]["max_after_warmup"] <= counts["open_fds"]["after_warmup"],
            "pybullet_clients_flat":
                counts["pybullet_clients"]["max_after_warmup"] <= counts["pybullet_clients"]["after_warmup"],
            **{f"{m}_step_time_drift_le_10pct": abs(d) <= STEP_DRIFT_MAX_PCT for m, d in drift.items()},
        },
    }


def summary_markdown(summary: dict, labels: dict[str, str]) -> str:
    rows = [
        ("resident memory growth after the warm-up", f"{summary['memory_growth_pct']:+.2f} %",
         f"<= {MEMORY_GROWTH_MAX_PCT:g} %", summary["targets_met"]["memory_growth_le_5pct"]),
        ("open file descriptors (after warm-up -> max)",
         f"{summary['open_fds']['after_warmup']} -> {summary['open_fds']['max_after_warmup']}", "no growth",
         summary["targets_met"]["open_fds_flat"]),
        ("live pybullet clients (after warm-up -> max)",
         f"{summary['pybullet_clients']['after_warmup']} -> {summary['pybullet_clients']['max_after_warmup']}",
         "no growth", summary["targets_met"]["pybullet_clients_flat"]),
        *[(f"median step time drift, {label}", f"{summary['step_time_drift_pct'][m]:+.2f} %",
           f"within ±{STEP_DRIFT_MAX_PCT:g} %", summary["targets_met"][f"{m}_step_time_drift_le_10pct"])
          for m, label in labels.items()],
    ]
    table = pd.DataFrame(rows, columns=["measure", "measured", "target", "met"])
    return (f"# Soak: {summary['episodes']} episodes of {', '.join(labels.values())} in one process\n\n"
            f"Warm-up {summary['warmup']} episodes; step-time windows of {summary['window']} episodes.\n\n"
            + markdown_table(table) + "\n")


def draw_soak_figure(soak: pd.DataFrame, warmup: int, out_dir: Path, labels: dict[str, str]) -> list[Path]:
    fig, axes = plt.subplots(4, 1, figsize=(7, 8.5), sharex=True)
    panels = (("rss_mb", "resident memory [MiB]"), ("open_fds", "open file descriptors"),
              ("pybullet_clients", "live pybullet clients"))
    for ax, (column, label) in zip(axes, panels):
        ax.plot(soak.episode, soak[column], lw=1)
        ax.set_ylabel(label)
    axes[2].set_ylim(-0.5, max(2, soak.pybullet_clients.max() + 1))
    for method, label in labels.items():
        column = soak[f"{method}_step_ms"]
        line, = axes[3].plot(soak.episode, column, lw=0.5, alpha=0.3)
        axes[3].plot(soak.episode, column.rolling(25, min_periods=1).median(), color=line.get_color(),
                     lw=1.5, label=f"{label} (25-episode median)")
    # Scaled to the settled medians: the first episode's CNN warm-up would flatten every trend.
    settled = [soak[f"{m}_step_ms"].iloc[warmup:].rolling(25, min_periods=1).median().max() for m in labels]
    axes[3].set_ylim(0, 1.4 * max(settled))
    axes[3].set_ylabel("median step time [ms]")
    axes[3].set_xlabel("episode")
    axes[3].legend(fontsize=7)
    for ax in axes:
        ax.axvline(warmup - 1, color="grey", lw=0.8, ls=":")
        ax.grid(alpha=0.3)
    axes[0].set_title("Soak: one process, fresh scenes (dotted: end of warm-up)")
    fig.tight_layout()
    return save_figure(fig, out_dir, "soak")


def write_soak_outputs(run_dir: Path, warmup: int, window: int, labels: dict[str, str]) -> dict:
    """`labels`: each method's name (its soak.csv columns) and label, in the run's order."""
    soak = pd.read_csv(run_dir / "soak.csv")
    summary = soak_summary(soak, warmup, window, list(labels))
    write_text(summary_markdown(summary, labels), run_dir / "soak.md")
    draw_soak_figure(soak, warmup, run_dir, labels)
    return summary
