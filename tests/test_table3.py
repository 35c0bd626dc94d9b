"""Table 3 from a hand-made trials.csv whose statistics are known, and the smoke pipeline."""

import importlib.util
import json
import shutil

import numpy as np
import pandas as pd
import pytest

from conftest import compose_config, compose_raw
from mts.analysis.run_files import NEEDED_COLUMNS
from mts.analysis.table3 import build_table3, table3_criteria, vs_paper_markdown
from mts.core.errors import UserError

# The smoke run's trials run on a local Ray cluster too (one at a time, test_ray.py's group), and
# its cache serves the module's other pipeline tests, which so run in the same test process.
pytestmark = pytest.mark.xdist_group("ray")


def _row(trial, method, steps, start, final, end):
    return {"trial": trial, "method": method, "steps": steps, "stop_reason": "gradient_converged", "start_size": start,
            "final_size": final, "final_x": end[0], "final_y": end[1], "final_z": end[2]}


@pytest.fixture
def hand_made():
    return pd.DataFrame([
        _row(0, "3dmts", 40, 0.02, 0.30, (0.30, 0.60, 0.70)),
        _row(0, "deep_3dmts", 35, 0.02, 0.31, (0.30, 0.60, 0.71)),   # 10 mm apart, 1 point
        _row(1, "3dmts", 30, 0.01, 0.28, (0.28, 0.55, 0.70)),
        _row(1, "deep_3dmts", 33, 0.01, 0.25, (0.28, 0.58, 0.74)),   # 50 mm apart, 3 points
        _row(2, "deep_3dmts", 20, 0.03, 0.29, (0.29, 0.62, 0.69)),   # rows need not be ordered
        _row(2, "3dmts", 32, 0.03, 0.29, (0.29, 0.62, 0.69)),        # same end point
    ])


@pytest.fixture(scope="module")
def smoke_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("smoke_cache")


def test_means_maxima_minima_and_deltas(hand_made):
    table = build_table3(hand_made, "deep_3dmts", "3dmts", examples=[1, 0])
    assert list(table.index) == ["mean", "max", "min", "Ex 1", "Ex 2"]
    np.testing.assert_allclose(table.loc["mean"], [88 / 3, -14 / 3, 20.0, 2.0, 85 / 3, 4 / 3])
    np.testing.assert_allclose(table.loc["max"], [35, 3, 50.0, 3.0, 31.0, 3.0])
    np.testing.assert_allclose(table.loc["min"], [20, -12, 0.0, 1.0, 25.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(table.loc["Ex 1"], [33, 3, 50.0, 1.0, 25.0, 3.0])
    np.testing.assert_allclose(table.loc["Ex 2"], [35, -5, 10.0, 2.0, 31.0, 1.0])
    text = vs_paper_markdown(table, "series1")
    assert "(33.4)" in text and "(-12)" in text  # our cells beside the paper's


def test_the_criteria_judge_deep_3dmts_against_the_baseline(hand_made):
    trials = hand_made.assign(final_occlusion=[0.0, 0.0, 0.0, 0.2, 0.05, 0.0])  # trial 1's Deep run stays hidden
    criteria = table3_criteria(trials, "deep_3dmts", "3dmts").set_index("criterion").value
    np.testing.assert_allclose(criteria.values, [8.0, 20.0, 4 / 3, 85 / 3, (0.85 / 3) / (0.06 / 3)])
    holds = table3_criteria(trials, "deep_3dmts", "3dmts").holds.tolist()
    assert holds[0] is False and holds[2:] == [True, True, True]  # 8 of 12 clear fails; the rest hold
    assert table3_criteria(trials.assign(final_occlusion=0.0), "deep_3dmts", "3dmts").holds.iloc[0]  # 12 of 12 clear
    on_a_neighbour = trials.assign(final_occlusion=0.0,
                                   stop_reason=trials.method.map({"3dmts": "gradient_converged",
                                                                  "deep_3dmts": "wrong_fruit"}))
    assert table3_criteria(on_a_neighbour, "deep_3dmts", "3dmts").value.iloc[0] == 0.0  # none cleared the target


def test_missing_baseline_rows_are_an_error(hand_made):
    with pytest.raises(UserError, match="3dmts row"):
        build_table3(hand_made[~((hand_made.trial == 1) & (hand_made.method == "3dmts"))], "deep_3dmts", "3dmts")


def test_smoke_experiment_runs_the_whole_pipeline(tmp_path, smoke_cache, capsys):
    from mts.experiments.run import run

    out = tmp_path / "run"
    run(compose_raw(["+experiment=smoke", f"paths.cache_dir={smoke_cache}"]), out)
    for name in ("trials.csv", "trajectories.csv", "timings.csv", "table3.csv", "table3.md",
                 "table3_vs_paper.md", "summary.json", "stages.json", "fig4_series1.png", "fig4_series1.pdf",
                 "fig6_variation.png", "fig6_variation.pdf", "start_images/trial_00.png"):
        assert (out / name).stat().st_size > 0, name
    trials = pd.read_csv(out / "trials.csv")
    assert sorted(trials.method.unique()) == ["3dmts", "deep_3dmts"] and trials.trial.nunique() == 2
    table3 = pd.read_csv(out / "table3.csv")
    assert list(table3["row"]) == ["mean", "max", "min", "Ex 1", "Ex 2"] and set(table3.method) == {"deep_3dmts"}
    stages = json.loads((out / "stages.json").read_text())
    assert not stages["dataset"]["cache_hit"] and not stages["train"]["cache_hit"]
    assert_videos_outline_the_fruit(out, trials=[0, 1])
    from mts.pipeline.videos import main as redraw_videos

    from omegaconf import OmegaConf

    drawn = (out / "videos" / "trial_01.gif").read_bytes()
    assert OmegaConf.load(out / ".hydra" / "config.yaml") == compose_raw(["+experiment=smoke",
                                                                          f"paths.cache_dir={smoke_cache}"])
    assert redraw_videos([str(out), "1"]) == 0  # redrawn from the run's files and the scene seed
    assert (out / "videos" / "trial_01.gif").read_bytes() == drawn
    assert redraw_videos([str(tmp_path / "nowhere")]) == 1 and redraw_videos([str(out), "7"]) == 1  # one line each
    from mts.analysis.redraw import main as redraw_tables

    table = (out / "table3.csv").read_bytes()
    assert redraw_tables([str(out)]) == 0 and (out / "table3.csv").read_bytes() == table
    for name in NEEDED_COLUMNS:  # what the tables read is what the run wrote
        assert set(NEEDED_COLUMNS[name]) <= set(pd.read_csv(out / name).columns), name
    damaged = tmp_path / "damaged"
    trials_text = (out / "trials.csv").read_text()
    for name, edit, message in [
            ("settings.json", "{", "cannot read {path}: Expecting property name"),
            ("settings.json", '{"methods": [{"name": "3dmts"}], "reference": "3dmts"}',
             "{path} is not a run's settings: its methods must be a list of {{name, label}} entries"),
            ("trials.csv", "garbage\n", "{path} is not a run's trials.csv: it lacks the column(s) trial,"),
            ("trials.csv", trials_text + trials_text.splitlines()[-1] + "\n",  # a row pasted twice
             "{path} is not a run's trials.csv: it has trial 1, method "),
            ("trials.csv", "".join(line for line in trials_text.splitlines(keepends=True) if ",3dmts," not in line),
             "trials.csv lacks a 3dmts row for trials [0, 1]"),
            ("trajectories.csv", "", "cannot read {path}: No columns to parse")]:
        shutil.rmtree(damaged, ignore_errors=True)
        shutil.copytree(out, damaged)
        (damaged / name).write_text(edit)  # a file cut short, or not the run's
        capsys.readouterr()
        assert redraw_tables([str(damaged)]) == 1
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("mts: " + message.format(path=damaged / name)), lines
    # a second run reuses both caches and only evaluates; its trials run in two worker
    # processes, which must not change a byte of what they record. Its folder holds an earlier
    # run's record, and its cache path comes from a resolver that only this process has: the
    # workers build from the run's own record, as the run resolved it
    again = tmp_path / "again"
    shutil.copytree(out / ".hydra", again / ".hydra")
    second = compose_raw(["+experiment=smoke", "paths.cache_dir=${driver_only_cache:}", "evaluation.workers=2",
                          "evaluation.videos=[]"])
    OmegaConf.register_new_resolver("driver_only_cache", lambda: str(smoke_cache))
    try:
        run(second, again)
    finally:
        OmegaConf.clear_resolver("driver_only_cache")
    assert OmegaConf.load(again / ".hydra" / "config.yaml") == second
    assert OmegaConf.load(again / ".hydra" / "resolved.yaml").paths.cache_dir == str(smoke_cache)
    assert not (again / "videos").exists()  # and, compared below, the same trajectories without videos
    stages = json.loads((again / "stages.json").read_text())
    assert stages["dataset"]["cache_hit"] and stages["train"]["cache_hit"]
    compared = ["trials.csv", "trajectories.csv", "table3.csv", "summary.json",
                *(f"start_images/{p.name}" for p in (out / "start_images").iterdir())]
    for name in compared:
        assert (again / name).read_bytes() == (out / name).read_bytes(), name
    if importlib.util.find_spec("ray") is not None:  # the extra: the trials as Ray tasks, the same bytes
        on_ray = tmp_path / "on_ray"
        run(compose_raw(["+experiment=smoke", f"paths.cache_dir={smoke_cache}", "executor=ray", "executor.num_cpus=2",
                         "evaluation.workers=0", "evaluation.videos=[]"]), on_ray)
        for name in compared:
            assert (on_ray / name).read_bytes() == (out / name).read_bytes(), name


def test_evaluation_seeds_must_not_touch_the_training_seeds(tmp_path, smoke_cache, tiny_model):
    """Refused before any work where the run makes the data; from the data's own seeds after
    reading a given checkpoint."""
    from mts.experiments.run import run

    with pytest.raises(UserError, match="trials.seed=100000 is invalid: its candidate seeds"):
        run(compose_raw(["+experiment=smoke", f"paths.cache_dir={smoke_cache}", "trials.seed=100000"]),
            tmp_path / "run")
    assert not (tmp_path / "run").exists()
    checkpoint = tiny_model / "checkpoints" / "best.ckpt"
    with pytest.raises(UserError, match="used to make the training"):
        run(compose_raw(["+experiment=smoke", f"paths.cache_dir={smoke_cache}", "trials.seed=100000",
                         f"evaluation.checkpoint={checkpoint}"]), tmp_path / "given")


def test_paper_experiment_reports_both_series(tmp_path, smoke_cache):
    from mts.experiments.run import run

    overrides = ["+experiment=paper", f"paths.cache_dir={smoke_cache}", "camera.image_size=128",
                 "dataset.n_trajectories=3", "dataset.samples_per_trajectory=6", "dataset.n_early=2",
                 "dataset.n_middle=1", "dataset.n_last=2", "model.input_size=64", "train.epochs=1",
                 "train.lr_decay_epoch=1",
                 "train.batch_size=4", "trials.n_trials=2", "evaluation.examples=[0,1]", "controller.max_steps=60",
                 "evaluation.videos=[]", "evaluation.workers=2", "progress=false"]  # the smoke test draws the videos
    out = tmp_path / "paper"
    run(compose_raw(overrides), out, overrides)
    report = (out / "report.md").read_text()
    assert "series1" in report and "series2" in report and "fig3_loss.png" in report
    # Fig. 3's MSEs beside the paper's name the samples they are on: this run's data, not the paper's
    fingerprint = json.loads((out / "metrics.json").read_text())["dataset_fingerprint"]
    data = json.loads((smoke_cache / "datasets" / fingerprint / "dataset.json").read_text())
    assert f"| training / validation samples | {data['n_train']} / {data['n_val']} | 1155 / 495 |" in report
    assert f"dataset `{fingerprint}`" in report and "views past each trajectory's best view" in report
    # ... as the series recorded them from the checkpoint, so the report needs no cache to say so
    recorded = json.loads((out / "table3_series1" / "settings.json").read_text())["models"]["deep_3dmts"]
    assert recorded["dataset"] == fingerprint
    assert (recorded["training_data"]["train"], recorded["training_data"]["val"]) == (data["n_train"], data["n_val"])
    for name in ("table3_series1/fig4_series1.png", "table3_series2/fig5_series2.png", "fig3_loss.png"):
        assert (out / name).stat().st_size > 0, name
    assert len(pd.read_csv(out / "table3_series1" / "trials.csv")) == 4  # the override reached both series
    _assert_the_report_stands_without_fig3(out, tmp_path / "report_copy")
    # The trials start where their series' evaluation.start_offset says (the data's is 0 in both),
    # whichever of the two workers ran them.
    start = np.array(compose_config(["+experiment=table3_series2"]).scene.start_position)
    for series, reach in (("series1", 0.0), ("series2", 0.05)):
        steps = pd.read_csv(out / f"table3_{series}" / "trajectories.csv")
        offsets = steps[steps.step == 0][["x", "y", "z"]].to_numpy() - start
        assert np.abs(offsets).max() <= reach + 1e-9 and (reach == 0.0 or np.abs(offsets).max() > 0.01), series
    from mts.experiments.record import rerun

    again = tmp_path / "series1_again"  # a sub-run reruns alone from the record in its folder
    rerun(out / "table3_series1", again)
    for name in ("trials.csv", "trajectories.csv", "table3.csv", "trial_measures.csv", "settings.json"):
        assert (again / name).read_bytes() == (out / "table3_series1" / name).read_bytes(), name


def _assert_the_report_stands_without_fig3(out, copy):
    """A studied method that learns nothing, or a checkpoint trained elsewhere (no metrics.json
    beside it), gives a report without Fig. 3 and says why, instead of failing after both series."""
    import json
    import shutil

    from mts.analysis.paper_report import write_report

    series = ["table3_series1", "table3_series2"]
    shutil.copytree(out, copy)
    (copy / "report.md").unlink()
    assert write_report(copy, series).read_bytes() == (out / "report.md").read_bytes()  # a function of the files
    settings_file = copy / "table3_series1" / "settings.json"
    settings = json.loads(settings_file.read_text())
    for models, says in (({"deep_3dmts": {"checkpoint": str(copy / "elsewhere" / "checkpoints" / "best.ckpt"),
                                          "precision": "32-true", "pretrained": False}}, "trained elsewhere"),
                         ({}, "deep_3dmts learns nothing")):
        settings_file.write_text(json.dumps({**settings, "models": models}))
        report = write_report(copy, series).read_text()
        assert says in report and "## Fig. 3" not in report and "## series2" in report


def assert_videos_outline_the_fruit(run_dir, trials):
    """Each trial's GIF exists; in its first frame the green outline surrounds the fruit that the
    segmenter finds in the start image (the same pose for both methods)."""
    from PIL import Image

    from mts.vision.segmentation import FruitSegmenter

    for trial in trials:
        gif = Image.open(run_dir / "videos" / f"trial_{trial:02d}.gif")
        assert gif.n_frames >= 2
        frame = np.asarray(gif.convert("RGB"))
        start = np.asarray(Image.open(run_dir / "start_images" / f"trial_{trial:02d}.png").convert("RGB"))
        view = frame.shape[1] // 2
        frame = frame[frame.shape[0] - view:]  # the views, below the text band
        scale = view // start.shape[0]
        u, v = FruitSegmenter(compose_config().segmentation)(start).centroid
        for half in (frame[:, :frame.shape[1] // 2], frame[:, frame.shape[1] // 2:]):
            green = (half[..., 1] > 200) & (half[..., 0] < 90) & (half[..., 2] < 90)
            rows, cols = np.nonzero(green)
            assert len(rows) > 20
            assert cols.min() < u * scale < cols.max() and rows.min() < v * scale < rows.max()
            assert abs(cols.mean() - u * scale) < 0.25 * frame.shape[0]  # the outline sits on the fruit
