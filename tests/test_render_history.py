"""An image is a function of the scene and the camera pose alone, never of what was rendered before."""

import hashlib

import numpy as np

from conftest import compose_config
from mts.control.episode import run_episode, run_methods
from mts.control.methods import data_servo
from mts.geometry import array_poses
from mts.config.setting import data_setting
from mts.sim.scenarios import scene_for_seed


def _digest(images) -> str:
    return hashlib.sha256(b"".join(image.tobytes() for image in images)).hexdigest()


def _trajectory_views(cfg, scene):
    """Every camera pose of a real 3DMTS episode (333 views at 256 px for seed 5)."""
    servo = data_servo(cfg)
    records = run_episode(scene.render, servo, scene.layout.start, cfg.controller, cfg.camera).records
    return [pose for record in records for pose in array_poses(record.pose, servo.source.offsets)]


def test_renders_do_not_depend_on_earlier_renders_or_ground_truth_queries():
    cfg = compose_config(["progress=false"])  # 256 px: TinyRenderer's history showed at this size
    with scene_for_seed(data_setting(cfg), 5) as scene:
        poses = _trajectory_views(cfg, scene)
        reference = _digest(scene.render(p) for p in poses)
        assert _digest(scene.render(p) for p in poses) == reference  # the same views again
        scene.render(poses[0])  # one more render: an odd number of renders before the next pass
        assert _digest(scene.render(p) for p in poses) == reference
        scene.occlusion(poses[3])
        scene.render_with_mask(poses[5])
        scene.fruit_pixels(poses[7], with_leaf=False)
        assert _digest(scene.render(p) for p in poses) == reference
        with scene_for_seed(data_setting(cfg), 5) as fresh:
            assert _digest(fresh.render(p) for p in poses) == reference  # a fresh world agrees
        occlusions = [scene.occlusion(p) for p in poses[::40]]
        assert [scene.occlusion(p) for p in poses[::40]] == occlusions  # ground truth is repeatable too


def test_the_methods_of_a_trial_see_identical_start_images():
    cfg = compose_config(["progress=false"])
    with scene_for_seed(data_setting(cfg), 5) as scene:
        start = scene.layout.start
        seen = []

        def recording_render(pose):
            image = scene.render(pose)
            if np.array_equal(pose.position, start.position):
                seen.append(image)
            return image

        scene.occlusion(start)  # the eligibility check comes first in every trial
        results = run_methods(recording_render, [data_servo(cfg)] * 2, start, cfg.controller, cfg.camera)
        assert len(seen) == 2 and seen[0].tobytes() == seen[1].tobytes()
        assert [r.steps for r in results][0] == [r.steps for r in results][1]
        assert _digest(r.records[-1].pose.position for r in results[:1]) == _digest(
            r.records[-1].pose.position for r in results[1:])
