"""Everything a series run reports, rebuilt from its files: Table 3, the comparison with the
paper, a summary and the figures. `python -m mts.analysis.redraw RUN_DIR` calls this."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from mts.analysis.series_figures import fig4_series1, fig5_series2, fig6_variation
from mts.analysis.table3 import build_table3, per_trial, table3_markdown, vs_paper_markdown
from mts.core.files import write_csv, write_text
from mts.paper_numbers import UNOCCLUDED_FINAL


def method_summary(trials: pd.DataFrame) -> dict:
    out = {}
    for method, rows in trials.groupby("method"):
        out[method] = {
            "trials": int(len(rows)), "steps_mean": float(rows.steps.mean()),
            "final_occlusion_le_5pct": int((rows.final_occlusion <= UNOCCLUDED_FINAL).sum()),
            "start_size_pct_mean": float(100 * rows.start_size.mean()),
            "final_size_pct_mean": float(100 * rows.final_size.mean()),
            "final_over_start_mean": float((rows.final_size / rows.start_size).mean()),
            "final_over_start_of_means": float(rows.final_size.mean() / rows.start_size.mean()),
            "stop_reasons": {k: int(v) for k, v in rows.stop_reason.value_counts().items()},
        }
    return out


def write_series_outputs(run_dir: Path) -> dict:
    settings = json.loads((run_dir / "settings.json").read_text())
    series = settings["series"]
    trials = pd.read_csv(run_dir / "trials.csv")
    examples = settings["examples"] if series == "series1" else []
    table = build_table3(trials, examples)
    write_csv(table.reset_index(), run_dir / "table3.csv")
    init = "ImageNet-pretrained" if settings["pretrained"] else "random-init"
    write_text(table3_markdown(table, f"Table 3, {series} ({len(per_trial(trials))} trials; CNN {init}, "
                                      f"{settings['precision']}; renderer {settings['renderer']})"),
               run_dir / "table3.md")
    write_text(vs_paper_markdown(table, series), run_dir / "table3_vs_paper.md")
    summary = method_summary(trials)
    metrics = per_trial(trials)
    summary["deep_3dmts"]["final_position_delta_mm_mean"] = float(metrics.final_position_delta_mm.mean())
    summary["deep_3dmts"]["final_size_delta_pp_mean"] = float(metrics.final_size_delta_pp.mean())
    write_text(json.dumps(summary, indent=2) + "\n", run_dir / "summary.json")
    if series == "series1":
        fig4_series1(run_dir, examples)
    else:
        fig5_series2(run_dir)
    fig6_variation(run_dir)
    return summary
