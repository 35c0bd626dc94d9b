"""report.md of a `+experiment=paper` run: settings, Fig. 3 against the paper, and each series'
Table 3 and figures, from the files the runs wrote."""

from __future__ import annotations

import json
from pathlib import Path

from mts.analysis.run_methods import from_settings
from mts.core.files import copy_file, write_text
from mts.paper_numbers import FINAL_TRAIN_MSE, FINAL_VAL_MSE, PAPER_SPLIT, SERIES2_GROWTH, UNOCCLUDED_FINAL


def write_report(out_dir: Path, series_dirs: list[str]) -> Path:
    """report.md: settings, Fig. 3 against the paper, and each series' Table 3 and figures."""
    lines = ["# Deep-3DMTS reproduction report", ""]
    first = json.loads((out_dir / series_dirs[0] / "settings.json").read_text())
    network, fig3 = _network_sections(out_dir, first)
    lines += ["## Settings", "", *network, f"- renderer: {first['renderer']}", "", *fig3]
    for name in series_dirs:
        folder = out_dir / name
        settings = json.loads((folder / "settings.json").read_text())
        summary = json.loads((folder / "summary.json").read_text())
        names = from_settings(settings)
        deep, base = summary[names.studied], summary[names.reference]
        lines += [f"## {settings['series']} ({name}, first scene seed {settings['first_seed']})", "",
                  (folder / "table3_vs_paper.md").read_text().split("\n", 2)[2].strip(), "",
                  f"- Deep-3DMTS final occlusion ≤ {100 * UNOCCLUDED_FINAL:g} %: "
                  f"{deep['final_occlusion_le_5pct']} of {deep['trials']} "
                  f"(baseline {base['final_occlusion_le_5pct']})",
                  f"- final/start fruit size, ratio of the means: Deep-3DMTS {deep['final_over_start_of_means']:.1f}, "
                  f"baseline {base['final_over_start_of_means']:.1f} "
                  f"(paper, Series 2: {SERIES2_GROWTH[0]} / {SERIES2_GROWTH[1]}); "
                  f"mean of the per-trial ratios {deep['final_over_start_mean']:.1f} / "
                  f"{base['final_over_start_mean']:.1f}",
                  f"- stop reasons: Deep-3DMTS {deep['stop_reasons']}, baseline {base['stop_reasons']}", ""]
        for figure in sorted(folder.glob("fig*.png")):
            lines += [f"![{figure.stem}]({name}/{figure.name})", ""]
    return write_text("\n".join(lines) + "\n", out_dir / "report.md")


def _network_sections(out_dir: Path, settings: dict) -> tuple[list[str], list[str]]:
    """The studied method's network (settings lines) and Fig. 3 (copied beside the report); a line
    saying why there is no Fig. 3 where the studied method learns nothing or its checkpoint was
    trained elsewhere (no metrics.json beside it)."""
    studied = from_settings(settings).studied
    model = settings["models"].get(studied)
    if model is None:
        return [f"- {studied} learns nothing: no network, no Fig. 3"], []
    checkpoint = model["checkpoint"]
    model_dir = Path(checkpoint).parent.parent
    if not (model_dir / "metrics.json").is_file():
        return [f"- CNN: precision {model['precision']}, checkpoint `{checkpoint}`, trained elsewhere: no "
                "metrics.json beside it, so no Fig. 3"], []
    metrics = json.loads((model_dir / "metrics.json").read_text())
    for name in ("fig3_loss.png", "fig3_loss.pdf", "metrics.json"):
        copy_file(model_dir / name, out_dir / name)
    final = metrics["final"]
    weights = ("ImageNet-pretrained" if metrics["pretrained"]
               else "random initialisation (no ImageNet weights on this machine)")
    network = [f"- CNN: ResNet18, {weights}, "
               f"precision {metrics['precision']}, checkpoint `{checkpoint}`"]
    data, split = _training_data(model)
    return [*network, data], ["## Fig. 3: fine-tuning", "", "![Fig. 3](fig3_loss.png)", "",
                     "| | ours | paper |", "|---|---|---|",
                     f"| training / validation samples | {split} | {PAPER_SPLIT[0]} / {PAPER_SPLIT[1]} |",
                     f"| final train MSE | {final['train/mse']:.3f} | {FINAL_TRAIN_MSE} |",
                     f"| final validation MSE | {final['val/mse']:.3f} | {FINAL_VAL_MSE} |",
                     f"| validation R² x / y / z | {final['val/r2_x']:.2f} / {final['val/r2_y']:.2f} / "
                     f"{final['val/r2_z']:.2f} | |",
                     f"| validation median cosine | {final['val/median_cos']:.3f} | |", ""]


def _training_data(model: dict) -> tuple[str, str]:
    """The settings line on the network's training data, and its training / validation sample
    counts, as the series recorded them from the checkpoint: its MSEs are on these samples, which
    with views past the best view are not the paper's."""
    data = model.get("training_data")
    if data is None:
        return f"- training data: dataset `{model.get('dataset')}`, not recorded in its checkpoint", "–"
    past = data["beyond_best_view"]
    extra = (f", with {len(past)} views past each trajectory's best view (`beyond_best_view`)" if past
             else ", the paper's sampling")
    return (f"- training data: dataset `{model['dataset']}`, {data['trajectories']} trajectories, "
            f"{data['train'] + data['val']} samples{extra}"), f"{data['train']} / {data['val']}"
