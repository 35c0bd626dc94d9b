"""The hybrid controller's parts: the last-layer Laplace uncertainty, the threshold rule, and the
fallback to the array on exactly the uncertain steps."""

import re

import numpy as np
import pandas as pd
import pytest

from conftest import compose_config
from mts.core.errors import UserError
from mts.models.laplace import fit_last_layer_laplace
from mts.pipeline.uncertainty import (QUANTILES, EnsembleCalibration, EnsembleStepCalibration, cosine_error,
                                      ensemble_step_spread, ensemble_spread, step_error,
                                      laplace_calibration, read_calibration, threshold_by_rule)
from mts.pipeline.uncertainty_study import risk_coverage


def test_laplace_uncertainty_grows_away_from_the_training_features():
    rng = np.random.default_rng(0)
    train = rng.normal(size=(400, 5))
    laplace = fit_last_layer_laplace(train, prior=1.0)
    near, far = np.zeros(5), np.full(5, 4.0)
    assert laplace.uncertainty(far) > 5 * laplace.uncertainty(near)
    radii = [laplace.uncertainty(np.full(5, r)) for r in (0.0, 1.0, 2.0, 4.0)]
    assert radii == sorted(radii)
    phi = np.array([[1.0, 0.5, 0, 0, 0, 1.0]])  # the formula itself, with the bias column
    precision = np.hstack([train, np.ones((400, 1))]).T @ np.hstack([train, np.ones((400, 1))]) + np.eye(6)
    expected = np.sqrt(phi @ np.linalg.inv(precision) @ phi.T)[0, 0]
    np.testing.assert_allclose(laplace.uncertainty(phi[0, :5]), expected, rtol=1e-10)


def test_a_calibration_reads_back_as_it_was_written_and_nothing_else_does(tmp_path):
    """What the trial workers read from the run folder: the same fit, exactly; a file that is not
    one (an empty record, an array file holding pickled objects) is one line, unread."""
    rng = np.random.default_rng(1)
    laplace = laplace_calibration(rng.normal(size=(50, 4)), rng.normal(size=(20, 4)), rng.uniform(size=20), 0.05)
    ensemble = EnsembleCalibration(float("inf"), None, 0.25, 0.0, ("/cache/models/a/best.ckpt",))
    steps = EnsembleStepCalibration(0.9, 0.9, 0.2, 0.1, ("/cache/models/a/best.ckpt",), 0.001)
    for name, fit in (("laplace", laplace), ("ensemble", ensemble), ("steps", steps)):
        fit.write(tmp_path / name)
        back = read_calibration(tmp_path / name)
        assert back.record() == fit.record() and type(back) is type(fit)
    assert read_calibration(tmp_path / "ensemble") == ensemble and read_calibration(tmp_path / "steps") == steps
    good_steps = (tmp_path / "steps.json").read_text()
    for gain in ("0", "-0.001", '"fast"', "true"):  # the step it measures by must be a length
        (tmp_path / "steps.json").write_text(good_steps.replace('"step_gain": 0.001', f'"step_gain": {gain}'))
        with pytest.raises(UserError, match=r"not a calibration written by the run \(step_gain is") as err:
            read_calibration(tmp_path / "steps")
        assert "\n" not in str(err.value)
    assert np.array_equal(read_calibration(tmp_path / "laplace").laplace.covariance, laplace.laplace.covariance)
    loose = EnsembleCalibration(0.5, 0.8, 0.25, 0.2, ("/cache/models/b/best.ckpt",))
    ensemble.write(tmp_path / "hybrid_tol0.05")  # method names may hold a dot: each keeps its own file
    loose.write(tmp_path / "hybrid_tol0.10")
    assert read_calibration(tmp_path / "hybrid_tol0.05") == ensemble
    assert read_calibration(tmp_path / "hybrid_tol0.10") == loose
    good_npz, good_json = (tmp_path / "laplace.npz").read_bytes(), (tmp_path / "ensemble.json").read_text()
    np.save(tmp_path / "objects.npy", np.array([{"code": 1}], dtype=object), allow_pickle=True)
    damaged = [("laplace.npz", (tmp_path / "objects.npy").read_bytes()),  # pickled objects
               ("laplace.npz", good_npz[:40]), ("laplace.npz", b""),  # a cut-off archive, an empty file
               ("ensemble.json", "{}"), ("ensemble.json", good_json.replace('"threshold": Infinity',
                                                                            '"threshold": "high"'))]
    for name, content in damaged:
        for other, text in (("laplace.npz", good_npz), ("ensemble.json", good_json)):  # one damage at a time
            (tmp_path / other).write_bytes(text if isinstance(text, bytes) else text.encode())
        target = tmp_path / name
        target.write_bytes(content if isinstance(content, bytes) else content.encode())
        with pytest.raises(UserError, match="not a calibration written by the run"):
            read_calibration(target.with_suffix(""))


def test_the_threshold_sits_where_the_errors_above_it_pass_the_tolerance():
    uncertainty = np.arange(100.0)
    error = np.where(uncertainty >= 85, 0.2, 0.01)  # the 15 most uncertain views are wrong
    level, q = threshold_by_rule(uncertainty, error, tolerance=0.05)
    # q = 0.75: above it 24 views, 15 of them wrong: mean 0.13 >= 0.05 -> the first q qualifies
    assert q == QUANTILES[0] and level == np.quantile(uncertainty, 0.75)
    # q = 0.80: 20 views above, 15 wrong: 0.1525 < 0.17; q = 0.85: the 15 wrong ones, 0.2
    level, q = threshold_by_rule(uncertainty, error, tolerance=0.17)
    assert q == 0.85 and level == np.quantile(uncertainty, 0.85)
    assert threshold_by_rule(uncertainty, error, tolerance=0.5) == (float("inf"), None)  # never falls back


def test_risk_coverage_and_the_error_measures():
    error = np.array([0.0, 0.1, 0.2, 0.3])
    curve = risk_coverage(np.array([3.0, 2.0, 1.0, 0.0]), error)  # the most uncertain is the best one
    np.testing.assert_allclose(curve.risk, [0.3, 0.25, 0.2, 0.15])
    np.testing.assert_allclose(cosine_error(np.array([[1.0, 0, 0], [0, 1.0, 0]]), np.array([[2.0, 0, 0], [1.0, 0, 0]])),
                               [0.0, 1.0])
    same = np.array([[1.0, 0, 0]])
    assert ensemble_spread([same, 3 * same]) == 0.0
    assert ensemble_spread([same, -same]) == 1.0
    # In millimetres of the step (step_gain 1 mm per 1/m): members pointing opposite ways by short
    # steps, as near the best view, disagree less than members that agree in direction on long ones.
    np.testing.assert_allclose(ensemble_step_spread([0.5 * same, -0.5 * same], 0.001), [0.5])
    np.testing.assert_allclose(ensemble_step_spread([10 * same, 12 * same], 0.001), [1.0])
    assert ensemble_step_spread([same, same, same], 0.001) == 0.0
    np.testing.assert_allclose(ensemble_step_spread([10 * same, 12 * same], 0.002), [2.0])  # twice the step
    np.testing.assert_allclose(step_error(np.array([[3.0, 4.0, 0.0]]), np.zeros((1, 3)), 0.001), [5.0])


def test_the_hybrid_takes_the_arrays_step_exactly_where_it_is_unsure():
    from mts.control.episode import Method, observe_at
    from mts.control.methods import array_source
    from mts.control.sources import HybridSource
    from mts.config.setting import data_setting
    from mts.sim.scenarios import scene_for_seed
    from mts.vision.segmentation import FruitSegmenter

    cfg = compose_config(["camera.image_size=128", "progress=false"])
    array = array_source(cfg, cfg.segmentation)
    unsure = {"value": 0.0}

    def predict(rgb):  # a network that always says "forward", as sure as the test says
        return np.array([0.0, 0.0, 5.0]), unsure["value"], {"forward": 0.0}

    hybrid = HybridSource(predict, threshold=1.0, array=array, segmenter=FruitSegmenter(cfg.segmentation))
    with scene_for_seed(data_setting(cfg), 5) as scene:
        pose = scene.layout.start
        sure = observe_at(scene.render, hybrid, pose, 0, cfg.controller, cfg.camera)
        unsure["value"] = 2.0
        fell_back = observe_at(scene.render, hybrid, pose, 0, cfg.controller, cfg.camera)
        base = observe_at(scene.render, array, pose, 0, cfg.controller, cfg.camera)
    assert (sure.renders, sure.record.extras["fell_back"]) == (1, 0.0)
    np.testing.assert_array_equal(sure.record.grad, [0.0, 0.0, 5.0])
    assert (fell_back.renders, fell_back.record.extras["fell_back"]) == (9, 1.0)
    np.testing.assert_array_equal(fell_back.record.grad, base.record.grad)  # the 3DMTS step, bit for bit
    assert fell_back.record.fruit_size == base.record.fruit_size == sure.record.fruit_size
    assert isinstance(Method("h", "H", hybrid, 3).source, HybridSource)


def test_the_ensembles_members_are_among_the_networks_whose_training_seeds_the_run_avoids():
    """A hybrid given evaluation.checkpoint trains its members on the run's own dataset: their
    scene seeds must be kept off the evaluation as the first member's are."""
    from pathlib import Path

    from mts.pipeline.evaluation import forbidden_seeds
    from mts.pipeline.methods import RunMethods

    ensemble = EnsembleCalibration(0.5, 0.8, 0.3, 0.2, ("/cache/models/m1/best.ckpt", "/cache/models/m2/best.ckpt"))
    run = RunMethods([], "3dmts", {"hybrid": Path("/given.ckpt")}, {"hybrid": ensemble})
    networks = run.networks()
    assert networks == {"hybrid": Path("/given.ckpt"), "hybrid/member1": Path("/cache/models/m1/best.ckpt"),
                        "hybrid/member2": Path("/cache/models/m2/best.ckpt")}
    configs = {"hybrid": {"dataset_scene_seeds": [1, 2]}, "hybrid/member1": {"dataset_scene_seeds": [7, 8]},
               "hybrid/member2": {"dataset_scene_seeds": [7, 8]}}
    assert forbidden_seeds({name: configs[name] for name in networks}, Path("/nonexistent")) == {1, 2, 7, 8}


def test_the_uncertainty_study_refuses_a_checkpoint_outside_a_cache_in_one_line(tmp_path, tiny_model, capsys):
    """Its dataset is found beside the checkpoint in the cache: a copy elsewhere (however short
    its path) is one line, not an IndexError."""
    import shutil

    from mts.pipeline.uncertainty_study import main

    shutil.copy(tiny_model / "checkpoints" / "best.ckpt", tmp_path / "best.ckpt")
    assert main([str(tmp_path / "out"), str(tmp_path / "best.ckpt")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"mts: {tmp_path / 'best.ckpt'}: not a checkpoint in a cache"), err
    assert not (tmp_path / "out").exists()


def test_the_calibration_paths_are_fresh_scenes_drawn_as_the_trials_are():
    """The threshold's views: 3DMTS's paths on scenes from calibration_seed, drawn from the
    evaluation's start offset in its scene, under a dataset key of their own; the run's config is
    left as it was recorded."""
    from mts.config.methods import method_specs
    from mts.config.setting import data_setting, evaluation_setting
    from mts.pipeline.dataset import dataset_fingerprint
    from mts.pipeline.uncertainty import calibration_config

    cfg = compose_config(["+experiment=table3_series2", "evaluation.methods=[3dmts,hybrid]",
                          "method.hybrid.calibration_trajectories=7"])
    spec = next(s for s in method_specs(cfg) if s.name == "hybrid")
    views = calibration_config(cfg, spec)
    assert (views.dataset.seed, views.dataset.n_trajectories) == (spec.node["calibration_seed"], 7)
    assert views.dataset.beyond_best_view == cfg.dataset.beyond_best_view  # the training data's other keys
    drawn, trials = data_setting(views), evaluation_setting(cfg)
    assert drawn.start_offset == trials.start_offset == (-0.05, 0.05)
    assert type(drawn.scene) is type(trials.scene) and drawn.segmentation == trials.segmentation
    assert cfg.scene.start_offset == [0.0, 0.0] and data_setting(cfg).start_offset == (0.0, 0.0)  # untouched
    assert dataset_fingerprint(views) != dataset_fingerprint(cfg)


def test_the_calibration_views_are_every_path_step_the_array_measured(tmp_path):
    """Every row of trajectories.csv with a gradient, in order (a step where the fruit was lost has
    none); a file without the columns, or without a measured step, is one line naming it."""
    from mts.pipeline.uncertainty import path_views

    rows = pd.DataFrame({"trajectory_id": [0, 0, 1], "step": [0, 1, 0], "image": ["a.png", "b.png", "c.png"],
                         "grad_x": [1.0, np.nan, 2.0], "grad_y": [0.0, np.nan, 1.0], "grad_z": [3.0, np.nan, 0.5]})
    rows.to_csv(tmp_path / "trajectories.csv", index=False)
    assert path_views(tmp_path).image.tolist() == ["a.png", "c.png"]
    for bad, fragment in ((rows.drop(columns="grad_y"), "lacks the column(s) grad_y"),
                          (rows.iloc[1:2], "has no step with a measured gradient")):
        bad.to_csv(tmp_path / "trajectories.csv", index=False)
        with pytest.raises(UserError, match=re.escape(fragment)) as err:
            path_views(tmp_path)
        assert "\n" not in str(err.value) and "trajectories.csv" in str(err.value)
