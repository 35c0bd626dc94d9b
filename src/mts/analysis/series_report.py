"""Everything a series run reports, rebuilt from its files: Table 3, the comparison with the
paper, a summary and the figures. `python -m mts.analysis.redraw RUN_DIR` calls this."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from mts.analysis.run_files import read_json, read_table
from mts.analysis.series_figures import fig4_series1, fig5_series2, fig6_variation, mobility_along_paths
from mts.analysis.markdown import markdown_table
from mts.analysis.run_methods import from_settings
from mts.analysis.table3 import build_table3, methods_table, per_trial, table3_markdown, vs_paper_markdown
from mts.core.files import write_csv, write_text
from mts.paper_numbers import CLEAR_OCCLUSION, UNOCCLUDED_FINAL, has_examples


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


def _model_note(settings: dict, method: str) -> str:
    model = settings["models"].get(method)
    if model is None:
        return ""
    return f"CNN {'ImageNet-pretrained' if model['pretrained'] else 'random-init'}, {model['precision']}; "


def write_series_outputs(run_dir: Path) -> dict:
    """table3.csv holds the paper's table for every compared method against the reference, a block
    of rows each; table3.md the same as one table per method, after table3_methods.csv/.md (one
    row of means per method); table3_vs_paper.md the studied method's (the first compared one,
    Deep-3DMTS by default) beside the paper's."""
    settings = read_json(run_dir / "settings.json")
    names = from_settings(settings, str(run_dir / "settings.json"))
    series = settings["series"]
    trials = read_table(run_dir / "trials.csv")
    examples = settings["examples"] if has_examples(series) else []
    summary = method_summary(trials)
    sections, tables = [], []
    for method in names.compared:
        table = build_table3(trials, method, names.reference, examples)
        metrics = per_trial(trials, method, names.reference)
        sections.append(table3_markdown(table, f"Table 3, {series}: {names.labels[method]} against "
                                               f"{names.labels[names.reference]} ({len(metrics)} trials; "
                                               f"{_model_note(settings, method)}renderer {settings['renderer']})"))
        summary[method]["final_position_delta_mm_mean"] = float(metrics.final_position_delta_mm.mean())
        summary[method]["final_size_delta_pp_mean"] = float(metrics.final_size_delta_pp.mean())
        tables.append(table.reset_index().assign(method=method))
        if method == names.studied:
            write_text(vs_paper_markdown(table, series), run_dir / "table3_vs_paper.md")
    if tables:
        combined = pd.concat(tables, ignore_index=True)
        write_csv(combined[["method", *combined.columns[:-1]]], run_dir / "table3.csv")
    measures = read_table(run_dir / "trial_measures.csv")
    methods = methods_table(trials, measures, [(m, names.labels[m]) for m in names.names], names.reference)
    write_csv(methods, run_dir / "table3_methods.csv")
    overview = (f"# Methods against {names.labels[names.reference]}, {series} (means over the trials; clear: final "
                f"occlusion ≤ {100 * UNOCCLUDED_FINAL:g} %; overshoot rate: trials ended by the size stop; steps "
                f"to clear: until occlusion ≤ {100 * CLEAR_OCCLUSION:g} %)\n\n"
                + markdown_table(methods, float_format="{:.2f}"))
    write_text("\n\n".join([overview, *sections]), run_dir / "table3.md")
    trajectories = read_table(run_dir / "trajectories.csv")
    if "manipulability" in trajectories:  # a body with m(x) carried the camera (robot=panda)
        for method, rows in trajectories.groupby("method"):
            summary[method]["min_manipulability_mean"] = float(rows.groupby("trial").manipulability.min().mean())
        mobility_along_paths(run_dir, names)
    write_text(json.dumps(summary, indent=2) + "\n", run_dir / "summary.json")
    if has_examples(series):  # Fig. 4 draws the series' example trials; Fig. 5 every trial's path
        fig4_series1(run_dir, examples, names)
    else:
        fig5_series2(run_dir, names)
    fig6_variation(run_dir, names)
    return summary
