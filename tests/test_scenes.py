"""Scenes are components: the paper's Table 1 scene keeps its bytes and keys, the greenhouse
draws a plant within its ranges from a seed, and a user's scene is a YAML file and a class."""

import json
import os
import subprocess
import sys
from dataclasses import fields

import numpy as np
import pytest

from conftest import EXAMPLES, compose_config, compose_raw
from mts.pipeline.dataset import dataset_fingerprint
from mts.config.setting import data_setting, evaluation_setting
from mts.sim.scenarios import scene_for_seed
from mts.sim.scene import draw_layout
from mts.sim.world import OCCLUDER, TARGET, World
from mts.vision.segmentation import FruitSegmenter

GREENHOUSE = ["scene=greenhouse", "camera.image_size=128"]


def test_the_datasets_key_follows_its_scene_and_renderer_not_the_evaluations_keys():
    paper = dataset_fingerprint(compose_config([]))
    assert dataset_fingerprint(compose_config(["scene=greenhouse"])) != paper
    assert dataset_fingerprint(compose_config(["renderer=egl"])) != paper
    assert dataset_fingerprint(compose_config(["renderer.ambient=0.5"])) != paper
    assert dataset_fingerprint(compose_config(["evaluation.series=series2", "trials.n_trials=3"])) == paper


def test_a_greenhouse_world_leaves_nothing_on_the_disk(tmp_path, monkeypatch):
    """Its meshes reach pybullet in memory; its textures' files go once the bodies are made."""
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    cfg = compose_config(GREENHOUSE)
    with scene_for_seed(data_setting(cfg), 3) as scene:
        assert any(body.texture is not None for body in scene.layout.bodies)
        assert scene.render(scene.layout.start).std() > 20 and scene.occlusion(scene.layout.start) < 1
        assert list(tmp_path.iterdir()) == []
    assert list(tmp_path.iterdir()) == []


def _neighbours(columns: dict) -> list[np.ndarray]:
    count = len([k for k in columns if k.startswith("neighbour_") and k.endswith("_x")])
    return [np.array([columns[f"neighbour_{j}_{a}"] for a in "xyz"]) for j in range(1, count + 1)]


def test_the_greenhouse_draws_its_plants_within_the_ranges_of_its_file():
    cfg = compose_config(GREENHOUSE)
    s = cfg.scene
    counts = set()
    for seed in range(30):
        layout = s.draw(seed, s.start_offset)
        columns = layout.columns
        leaves = len([k for k in columns if k.startswith("leaf_") and k.endswith("_x")])  # leaf_x: the occluder
        neighbours = _neighbours(columns)
        counts.add(len(neighbours))
        assert s.leaf_count[0] <= leaves <= s.leaf_count[1]
        assert s.neighbours.count[0] <= len(neighbours) <= s.neighbours.count[1]
        target = np.array([columns["fruit_x"], columns["fruit_y"], columns["fruit_z"]])
        centres = [target, *neighbours]
        gaps = [np.linalg.norm(a - b) for i, a in enumerate(centres) for b in centres[i + 1:]]
        assert all(gap >= s.neighbours.distance[0] for gap in gaps)  # none inside the target or each other
        assert s.light.diffuse[0] <= columns["light_diffuse"] <= s.light.diffuse[1]
        assert s.light.azimuth[0] <= columns["light_azimuth"] <= s.light.azimuth[1]
        assert sum(body.role == TARGET for body in layout.bodies) == 1
    assert len(counts) > 1  # some scenes have neighbours, some fewer


def test_a_greenhouse_seed_gives_the_same_plant_and_image_whatever_the_start_offset():
    still = compose_config(GREENHOUSE)
    offset = compose_config([*GREENHOUSE, "scene.start_offset=[-0.05,0.05]"])
    a, b = (draw_layout(data_setting(c), 7) for c in (still, offset))
    assert a.columns == b.columns and not np.allclose(a.start.position, b.start.position)
    with scene_for_seed(data_setting(still), 7) as first, scene_for_seed(data_setting(still), 7) as second:
        assert np.array_equal(first.render(first.layout.start), second.render(second.layout.start))
        assert first.render(first.layout.start).std() > 20  # a textured greenhouse, not a white void


def test_the_target_mask_counts_the_target_alone_not_its_red_neighbours():
    """A scene with a neighbouring fruit in view: the red pixels outnumber the target's, and the
    unoccluded world (the occlusion's denominator) holds the target without its neighbours."""
    cfg = compose_config(GREENHOUSE)
    segmenter = FruitSegmenter(cfg.segmentation)
    seed = next(seed for seed in range(50) if len(_neighbours(draw_layout(data_setting(cfg), seed).columns)) >= 2)
    with scene_for_seed(data_setting(cfg), seed) as scene:
        start = scene.layout.start
        rgb, target = scene.render_with_mask(start)
        red = segmenter.mask(rgb) > 0
        assert target.sum() > 0 and red.sum() > 1.2 * target.sum()
        assert (red & target).sum() > 0.8 * target.sum()
        alone = World(cfg.camera, cfg.renderer, tuple(b for b in scene.layout.bodies if b.role != OCCLUDER),
                      scene.layout.light, with_occluders=True)
        try:
            rgb_alone, seg_alone = alone.capture(start, with_mask=True)
            unoccluded = scene.fruit_pixels(start, with_leaf=False)
            assert unoccluded == (seg_alone == alone.target_id).sum()
            assert (segmenter.mask(rgb_alone) > 0).sum() <= 1.05 * unoccluded  # no red there but the target's
        finally:
            alone.close()


def test_a_users_scene_is_a_yaml_file_and_a_class(tmp_path):
    """examples/: a lone fruit, previewed through the CLI with no edit in mts."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(EXAMPLES), os.environ.get("PYTHONPATH", "")])}
    args = ["+experiment=scene_preview", "scene=lone_fruit", "trials.seed=3", "camera.image_size=64",
            f"hydra.run.dir={tmp_path / 'run'}", "--config-dir", str(EXAMPLES / "conf")]
    result = subprocess.run([sys.executable, "-m", "mts.experiments", *args], cwd=tmp_path, capture_output=True,
                            text=True, env=env, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    record = json.loads((tmp_path / "run" / "scene.json").read_text())
    assert record["scene"] == "lone_fruit.LoneFruit" and record["start_occlusion"] == 0.0
    assert 0.06 <= record["columns"]["fruit_width"] <= 0.09
    assert (tmp_path / "run" / "scene_preview.png").stat().st_size > 10_000


def _discs(*discs) -> np.ndarray:
    """A white image with red discs (u, v, radius)."""
    import cv2

    image = np.full((128, 128, 3), 255, np.uint8)
    for u, v, r in discs:
        cv2.circle(image, (u, v), r, (200, 10, 10), -1)
    return image


def test_the_target_rules_choose_the_largest_or_the_tracked_region():
    """A big red disc off-centre and a small one at the centre: the paper's rule takes the big one;
    the tracked rule starts at the centre, follows the point it is given, and loses a target that
    jumped farther than max_jump_px."""
    largest = FruitSegmenter(compose_config([]).segmentation)
    tracked = FruitSegmenter(compose_config(["segmentation=hsv_red_tracked"]).segmentation)
    image = _discs((20, 20, 15), (64, 64, 8))
    assert np.allclose(largest(image).centroid, (20, 20), atol=0.5)
    assert np.allclose(largest(image, near=(64, 64)).centroid, (20, 20), atol=0.5)  # it ignores the hint
    assert np.allclose(tracked(image).centroid, (64, 64), atol=0.5)
    assert np.allclose(tracked(image, near=(30, 25)).centroid, (20, 20), atol=0.5)
    assert not tracked(image, near=(120, 120)).found  # more than 40 px from both: lost


def test_the_tracked_target_is_kept_when_a_neighbour_looks_bigger():
    """Greenhouse seed 4: at the start the largest red region is a neighbouring fruit. 3DMTS with
    the paper's rule servoes to it and the trial ends as a wrong-fruit one; with the tracked rule it
    ends on the target, its view cleared."""
    from mts.control.episode import run_episode
    from mts.control.methods import data_servo
    from mts.pipeline.records import ended_on_another_fruit

    ends = {}
    for rule in ("hsv_red", "hsv_red_tracked"):
        cfg = compose_config([*GREENHOUSE, f"segmentation={rule}"])
        segmenter = FruitSegmenter(cfg.segmentation)
        with scene_for_seed(data_setting(cfg), 4) as scene:
            rgb, target = scene.render_with_mask(scene.layout.start)
            region = segmenter.segment(rgb)[2] > 0
            result = run_episode(scene.render, data_servo(cfg), scene.layout.start, cfg.controller, cfg.camera)
            ends[rule] = ((region & target).sum() / region.sum(), ended_on_another_fruit(scene, result, segmenter),
                          scene.occlusion(result.final_pose))
    assert ends["hsv_red"][0] < 0.5 and ends["hsv_red"][1]  # started and ended on the neighbour
    assert ends["hsv_red_tracked"][0] > 0.9 and not ends["hsv_red_tracked"][1] and ends["hsv_red_tracked"][2] <= 0.05


def test_randomized_data_is_drawn_in_table1_and_the_greenhouse_and_keyed_by_them_alone():
    """dataset=randomized draws the training data from the mixture of Table 1 and the greenhouse
    with the tracked rule while the run's scene (Table 1) stays the evaluation's; the data's key is
    that of a run whose own scene is the mixture, and the run's scene is no part of it."""
    from mts.control.methods import data_servo

    cfg = compose_config(["+experiment=table3_series2", "dataset=randomized"])
    data, trials = data_setting(cfg), evaluation_setting(cfg)
    assert type(data.scene).__name__ == "SceneMixture" and type(trials.scene).__name__ == "Table1Scene"
    assert type(data_servo(cfg).source.segmenter.cfg.target).__name__ == "TrackedBlob"
    assert type(trials.segmentation.target).__name__ == "LargestBlob"
    key = dataset_fingerprint(cfg)
    assert key == dataset_fingerprint(compose_config(
        ["+experiment=table3_series2", "dataset=paper", "scene=table1_and_greenhouse",
         "segmentation=hsv_red_tracked", f"dataset.n_trajectories={cfg.dataset.n_trajectories}"]))
    assert dataset_fingerprint(compose_config(["+experiment=table3_series2", "dataset=randomized",
                                               "scene.fruit.width=0.081"])) == key
    for changed in ("dataset.scene.members.greenhouse.leaf_count=[6,10]", "dataset.scene.weights.table1=2"):
        assert dataset_fingerprint(compose_config(["+experiment=table3_series2", "dataset=randomized",
                                                   changed])) != key


def _same(a, b) -> bool:
    if isinstance(a, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a is b if a is None else np.array_equal(a, b)


def test_a_mixture_member_draws_the_scene_it_gives_alone():
    """Each seed's scene is its chosen member's own scene for that seed, body for body; both
    members are chosen near their weights; a weight of 3:1 shifts the choice."""
    from collections import Counter

    mixture = compose_config(["scene=table1_and_greenhouse"]).scene
    alone = {"table1": compose_config().scene, "greenhouse": compose_config(["scene=greenhouse"]).scene}
    seeds = range(100000, 100008)
    chosen = {seed: mixture.member_for(seed) for seed in seeds}
    assert set(chosen.values()) == {"table1", "greenhouse"}
    for seed, name in chosen.items():
        mixed, own = mixture.draw(seed, (-0.05, 0.05)), alone[name].draw(seed, (-0.05, 0.05))
        assert mixed.columns == {**own.columns, "scene_member": float(sorted(alone).index(name))}
        assert mixed.light == own.light and len(mixed.bodies) == len(own.bodies)
        assert all(_same(getattr(a, f.name), getattr(b, f.name)) for a, b in zip(mixed.bodies, own.bodies)
                   for f in fields(a))
        np.testing.assert_array_equal(mixed.start.position, own.start.position)
    counts = Counter(mixture.member_for(seed) for seed in range(2000))
    assert 900 < counts["table1"] < 1100
    weighted = compose_config(["scene=table1_and_greenhouse", "scene.weights.table1=3"]).scene
    assert 1400 < Counter(weighted.member_for(seed) for seed in range(2000))["table1"] < 1600


def test_a_data_trajectory_that_ends_on_another_fruit_is_skipped(tmp_path):
    """Greenhouse seed 4 with the paper's rule: 3DMTS servoes to a neighbour (the test above), so
    its views would teach the way to that fruit; the data leaves the seed out as wrong_fruit."""
    from mts.pipeline.dataset_simulation import record_candidate, seed_folder

    cfg = compose_config(["camera.image_size=128", "+scene@dataset.scene=greenhouse"])
    summary = record_candidate(cfg, 4, tmp_path)
    assert summary["reason"] == "wrong_fruit" and summary["steps"] > 0
    assert not list(seed_folder(tmp_path, 4).glob("s*.png"))


@pytest.mark.parametrize("variant", ["table1_offset10", "two_leaves", "big_leaf", "shifted_light", "neighbour",
                                     "greenhouse"])
def test_an_ood_variant_changes_the_evaluation_alone(variant):
    """Each conf/ood/ variant changes the trials' scene, segmentation or starts; the training data
    (the run's scene and segmentation) and so the paper model's keys stay as they are."""
    paper = compose_config(["+experiment=table3_series2"])
    cfg = compose_config([f"ood={variant}", "+experiment=ood_series"])  # the sweeper puts its override first
    assert dataset_fingerprint(cfg) == dataset_fingerprint(paper)
    trials = evaluation_setting(cfg)
    layout, table1 = draw_layout(trials, 5), draw_layout(evaluation_setting(paper), 5)
    expected = {  # what the variant's seed-5 scene has that Table 1's has not
        "table1_offset10": lambda: trials.start_offset == (-0.1, 0.1),
        "two_leaves": lambda: sum(b.role == OCCLUDER for b in layout.bodies) == 2 and "leaf_2_x" in layout.columns,
        "big_leaf": lambda: trials.scene.leaf.length == pytest.approx(1.5 * paper.scene.leaf.length),
        "shifted_light": lambda: layout.light["lightDiffuseCoeff"] != paper.renderer.diffuse,
        "neighbour": lambda: "neighbour_1_x" in layout.columns and type(trials.segmentation.target).__name__
                             == "TrackedBlob",
        "greenhouse": lambda: type(trials.scene).__name__ == "GreenhouseScene",
    }[variant]
    assert expected()
    if variant not in ("table1_offset10", "big_leaf", "greenhouse"):  # Table 1's draws come first
        assert all(layout.columns[k] == v for k, v in table1.columns.items())


def test_a_trial_that_ends_on_another_fruit_is_a_failure_however_clear_its_view():
    import pandas as pd

    from mts.analysis.trial_figures import per_trial_measures

    rows = pd.DataFrame({"final_occlusion": [0.0, 0.0, 0.3], "stop_reason": ["gradient_converged", "wrong_fruit",
                                                                             "size_reached"],
                         "final_size": [0.3, 0.3, 0.4], "steps": [30, 30, 30], "final_x": [0.2] * 3,
                         "final_y": [0.6] * 3, "final_z": [0.7] * 3})
    measures = per_trial_measures(rows)
    assert list(measures["success"]) == [1.0, 0.0, 0.0]
    assert list(measures["wrong_fruit"]) == [0.0, 1.0, 0.0] and list(measures["overshoot"]) == [0.0, 0.0, 1.0]


def test_the_last_candidate_seed_may_give_the_last_trial_and_too_few_is_one_line():
    """trials.max_candidates == n_trials is allowed, so a run whose every candidate is eligible
    must end with its trials instead of reporting too few scenes."""
    from collections import Counter

    from mts.core.errors import UserError
    from mts.sim.scenarios import eligibility, eligible_trials

    cfg = compose_config(["camera.image_size=128", "trials.n_trials=1", "trials.max_candidates=1"])
    setting = evaluation_setting(cfg)
    segmenter = FruitSegmenter(setting.segmentation)
    seed = 1000
    while True:  # the first eligible seed from 1000
        scene = scene_for_seed(setting, seed)
        reason, _ = eligibility(cfg, scene, segmenter)
        scene.close()
        if reason is None:
            break
        seed += 1
    (trial,) = eligible_trials(cfg, setting, seed, Counter(), 1)
    assert trial.scene.layout.seed == seed
    trial.scene.close()
    with pytest.raises(UserError, match=r"only 1 of 2 eligible scenes among trials.max_candidates=1 seeds"):
        for trial in eligible_trials(cfg, setting, seed, Counter(), 2):
            trial.scene.close()


def test_other_fruit_with_the_largest_region_rule_is_one_warning_line(caplog):
    from mts.experiments.runner import warn_if_other_fruit

    with caplog.at_level("WARNING", logger="mts"):
        warn_if_other_fruit(data_setting(compose_config(GREENHOUSE)), "scene")
        warn_if_other_fruit(data_setting(compose_config([*GREENHOUSE, "segmentation=hsv_red_tracked"])), "scene")
        warn_if_other_fruit(data_setting(compose_config([])), "scene")
        warn_if_other_fruit(data_setting(compose_config([*GREENHOUSE, "scene.neighbours.count=[0,0]"])), "scene")
    (record,) = caplog.records
    assert "\n" not in record.getMessage() and "segmentation=hsv_red_tracked" in record.getMessage()


def test_a_series_on_the_greenhouse_warns_once_though_data_and_trials_are_both_checked(caplog, tmp_path):
    from mts.experiments.runner import checked_run

    with caplog.at_level("WARNING", logger="mts"):
        checked_run(compose_raw(["+experiment=smoke", *GREENHOUSE, f"paths.cache_dir={tmp_path}"]), [])
    assert len([r for r in caplog.records if "shows other fruit" in r.getMessage()]) == 1
