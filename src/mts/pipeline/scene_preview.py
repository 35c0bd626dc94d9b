"""A picture of one scene: an overview from beside the plant (the nine start cameras marked)
and the nine start views, the simulator's outline of the target drawn on each."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

from mts.analysis.plotting import save_figure
from mts.config.schema import RootConfig
from mts.config.setting import data_setting
from mts.core.files import write_text
from mts.geometry import Pose, array_poses, camera_array_offsets, look_along
from mts.sim.scenarios import scene_for_seed

OVERVIEW_EYE = np.array([-0.45, -0.05, 1.05])  # m: behind, beside and above the start
OVERVIEW_SIZE = 512  # px


def _outline(rgb: np.ndarray, mask: np.ndarray) -> np.ndarray:
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    out = rgb.copy()
    cv2.drawContours(out, contours, -1, (255, 230, 0), 1)
    return out


def _project(points: np.ndarray, pose: Pose, size: int, fov_deg: float) -> np.ndarray:
    """Pixel (u, v) of world points in a pinhole camera of the square image and vertical fov."""
    cam = (points - pose.position) @ pose.rotation
    focal = 0.5 * size / np.tan(np.deg2rad(fov_deg) / 2)
    return np.column_stack([focal * cam[:, 0] / cam[:, 2] + size / 2, focal * cam[:, 1] / cam[:, 2] + size / 2])


def scene_preview(cfg: RootConfig, seed: int, out_dir: Path) -> list[Path]:
    """Write scene_preview.png/pdf and scene.json (the layout's columns) for the scene of `seed`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    setting = data_setting(cfg)
    # The overview picture alone is drawn larger; the start views are the run's camera's.
    with scene_for_seed(replace(setting, camera=replace(setting.camera, image_size=OVERVIEW_SIZE)), seed) as scene:
        start = scene.layout.start
        poses = array_poses(start, camera_array_offsets(cfg.camera.radius, cfg.camera.angle_step_deg))
        target = np.array([scene.layout.columns["fruit_x"], scene.layout.columns["fruit_y"],
                           scene.layout.columns["fruit_z"]])
        eye = Pose(rotation=look_along(target - OVERVIEW_EYE), position=OVERVIEW_EYE)
        overview = scene.render(eye).copy()
        for u, v in _project(np.array([p.position for p in poses]), eye, OVERVIEW_SIZE, cfg.camera.fov_deg):
            cv2.circle(overview, (int(round(u)), int(round(v))), 4, (40, 90, 255), -1)
        occlusion = scene.occlusion(start)
        columns = scene.layout.columns
    with scene_for_seed(setting, seed) as scene:
        views = [_outline(*scene.render_with_mask(pose)) for pose in poses]
    fig = plt.figure(figsize=(12, 6), constrained_layout=True)
    grid = fig.add_gridspec(3, 6)
    ax = fig.add_subplot(grid[:, :3])
    ax.imshow(overview)
    ax.set_title(f"{type(setting.scene).__name__}, seed {seed}: overview (blue: the nine start cameras)")
    ax.axis("off")
    for i, view in enumerate(views):
        ax = fig.add_subplot(grid[i // 3, 3 + i % 3])
        ax.imshow(view)
        ax.set_title("reference" if i == 4 else f"camera {i}", fontsize=8)
        ax.axis("off")
    fig.suptitle(f"start views (yellow: the target's outline from the simulator); target {100 * occlusion:.0f} % "
                 "occluded at the reference camera")
    paths = save_figure(fig, out_dir, "scene_preview")
    plt.close(fig)
    record = {"seed": seed, "scene": setting.scene._target_, "start_occlusion": occlusion,
              "columns": {k: float(v) for k, v in columns.items()}}
    paths.append(write_text(json.dumps(record, indent=2) + "\n", out_dir / "scene.json"))
    return paths
