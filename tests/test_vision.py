"""Colour segmentation and the orientation step, on images rendered by the real simulator."""

import cv2
import numpy as np

from mts.control.orientation import centring_rotation
from mts.geometry import Pose
from mts.config.setting import data_setting
from mts.sim.scenarios import scene_for_seed
from mts.vision.segmentation import FruitSegmenter


def _views(cfg, seeds):
    """(occlusion, rgb, ground-truth mask) at the start pose and 0.15 m further in."""
    for seed in seeds:
        with scene_for_seed(data_setting(cfg), seed) as scene:
            start = scene.layout.start
            for pose in (start, start.moved(np.array([0.0, 0.0, 0.15]), np.zeros(3))):
                rgb, mask = scene.render_with_mask(pose)
                yield scene.occlusion(pose), rgb, mask


def test_segmentation_matches_the_simulator_mask(table1):
    segment = FruitSegmenter(table1.segmentation)
    checked = {"unoccluded": 0, "partly occluded": 0}
    for occlusion, rgb, mask in _views(table1, range(12)):
        n_parts, _ = cv2.connectedComponents(mask.astype(np.uint8))
        if mask.sum() < 200 or n_parts != 2:  # skip tiny or leaf-split fruit (largest part only)
            continue
        kind = "unoccluded" if occlusion < 1e-3 else "partly occluded" if occlusion < 0.9 else None
        if kind is None:
            continue
        blob = segment(rgb)
        truth = mask.mean()
        assert abs(blob.size - truth) / truth < 0.10, (kind, blob.size, truth)
        v, u = np.nonzero(mask)
        assert np.hypot(blob.centroid[0] - u.mean(), blob.centroid[1] - v.mean()) < 2.0
        checked[kind] += 1
    assert checked["unoccluded"] >= 3 and checked["partly occluded"] >= 3, checked


def test_no_fruit_in_view_is_reported_as_not_found(table1):
    with scene_for_seed(data_setting(table1), 0) as scene:
        away = Pose(scene.layout.start.rotation @ np.array([[-1.0, 0, 0], [0, 1, 0], [0, 0, -1]]),
                    scene.layout.start.position)  # turned round, looking away from the plant
        blob = FruitSegmenter(table1.segmentation)(scene.render(away))
    assert not blob.found and blob.size == 0.0


def test_orientation_step_reduces_the_centroid_error(table1):
    segment = FruitSegmenter(table1.segmentation)
    size, fov = table1.camera.image_size, np.deg2rad(table1.camera.fov_deg)
    with scene_for_seed(data_setting(table1), 0) as scene:
        pose = scene.layout.start.moved(np.zeros(3), np.array([0.12, -0.2, 0.0]))  # fruit off-centre
        errors = []
        for _ in range(3):
            blob = segment(scene.render(pose))
            errors.append(np.hypot(blob.centroid[0] - size / 2, blob.centroid[1] - size / 2))
            pose = pose.moved(np.zeros(3), centring_rotation(blob.centroid, size, fov, 0.5, 0.002))
    assert errors[0] > 40  # well off-centre to begin with
    assert errors[1] < 0.65 * errors[0] and errors[2] < 0.65 * errors[1], errors  # about halved each step
