"""Episode videos: what the reference camera saw, a panel per method of the run, side by side.

Frames are rendered after the episode from the poses in trajectories.csv and the scene seed in
trials.csv, so an episode's trajectory and timings are the same with or without videos. Each
frame shows the segmented fruit's outline, the method, the step, the fruit size and the
commanded direction (the gradient's image-plane part as an arrow from the image centre; its
depth part as the sign after "z"). A method that has stopped holds its last frame.
Writes videos/trial_NN.gif in the run folder.

    python -m mts.pipeline.videos RUN_DIR [TRIAL ...]   # redraw from a finished series run
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from mts.analysis.run_methods import RunMethodNames, read_run_methods
from mts.config.schema import RootConfig
from mts.config.setting import evaluation_setting
from mts.core.errors import UserError
from mts.core.files import atomic_path
from mts.geometry import Pose, look_along, quaternion_xyzw_to_matrix
from mts.sim.scenarios import scene_for_seed
from mts.vision.segmentation import FruitSegmenter

FRAME_MS = 200
BAND_PX = 62  # the text band above each view
OUTLINE, TEXT, ARROW = (0, 255, 0), (255, 255, 255), (255, 220, 0)


def pose_of(row) -> Pose:
    return Pose(rotation=quaternion_xyzw_to_matrix(np.array([row.qx, row.qy, row.qz, row.qw])),
                position=np.array([row.x, row.y, row.z]))


def upscaled(rgb: np.ndarray) -> tuple[np.ndarray, int]:
    """The view enlarged by whole pixels to at least 256 px (small renders stay legible), and the factor."""
    scale = max(1, 256 // rgb.shape[0])
    return np.ascontiguousarray(cv2.resize(rgb, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)), scale


def with_band(frame: np.ndarray, lines: list[str]) -> np.ndarray:
    """The frame under a band holding its text lines, so that the text hides none of the view."""
    band = np.full((BAND_PX, frame.shape[1], 3), 40, np.uint8)
    for i, text in enumerate(lines):
        cv2.putText(band, text, (6, 18 + 18 * i), cv2.FONT_HERSHEY_SIMPLEX, 0.45, TEXT, 1, cv2.LINE_AA)
    return np.concatenate([band, frame], axis=0)


def annotate(rgb: np.ndarray, segmenter: FruitSegmenter, row, label: str, stopped: str | None) -> np.ndarray:
    frame, scale = upscaled(rgb)
    outline = segmenter.outline(rgb)
    if outline is not None:
        cv2.drawContours(frame, [outline * scale], -1, OUTLINE, thickness=2)
    size = frame.shape[0]
    grad = np.array([row.grad_x, row.grad_y, row.grad_z])
    direction = ""
    if np.all(np.isfinite(grad)) and np.linalg.norm(grad) > 0:
        unit = grad / np.linalg.norm(grad)  # camera frame: x right, y down, z forward
        tip = (int(size / 2 + 0.4 * size * unit[0]), int(size / 2 + 0.4 * size * unit[1]))
        cv2.arrowedLine(frame, (size // 2, size // 2), tip, ARROW, 2, tipLength=0.2)
        direction = f"  z{'+' if unit[2] >= 0 else '-'}"
    return with_band(frame, [f"{label}  step {int(row.step)}", f"fruit {100 * row.fruit_size:.1f} %{direction}",
                             stopped or ""])


# Where a video's outside camera stands when an arm carries the array: beside the scene, level
# with the base's upper arm, looking at the space between the arm and the fruit.
OUTSIDE_EYE, OUTSIDE_AT = np.array([0.1, -0.3, 0.5]), np.array([0.08, 0.6, 0.35])


def outside_pose() -> Pose:
    return Pose(rotation=look_along(OUTSIDE_AT - OUTSIDE_EYE), position=OUTSIDE_EYE)


def outside_view(scene, robot, drawn: int, row) -> np.ndarray:
    """The arm at the row's joints, seen by the outside camera, labelled as a reference view is."""
    robot.pose_drawn(scene.observed_world.client, drawn, np.array([row[f"q{i}"] for i in range(1, 8)]))
    frame, _ = upscaled(scene.observed_world.capture(outside_pose(), with_mask=False)[0])
    return with_band(frame, ["outside view", f"m(x) {row.manipulability:.2f} of home",
                             f"IK residual {row.ik_residual_mm:.3f} mm"])


def trial_frames(cfg: RootConfig, trials: pd.DataFrame, trajectories: pd.DataFrame, trial: int,
                 names: RunMethodNames) -> list[np.ndarray]:
    """A panel per method; where an arm carried the array (joint columns in the trajectories), its
    outside view beside each method's reference view, the arm drawn into the scene's world."""
    rows = trials[trials.trial == trial]
    if rows.empty:
        raise UserError(f"evaluation.videos: trial {trial} is not in this run (trials {sorted(set(trials.trial))})")
    setting = evaluation_setting(cfg)
    segmenter = FruitSegmenter(setting.segmentation)
    methods = [m for m in names.names if m in set(rows.method)]
    paths = {m: trajectories[(trajectories.trial == trial) & (trajectories.method == m)].sort_values("step")
             for m in methods}
    reasons = dict(zip(rows.method, rows.stop_reason))
    frames = []
    with scene_for_seed(setting, int(rows.scene_seed.iloc[0])) as scene:
        arm = "q1" in trajectories and callable(getattr(cfg.robot, "draw_into", None))
        drawn = cfg.robot.draw_into(scene.observed_world.client) if arm else None
        for k in range(max(len(p) for p in paths.values())):
            views = []
            for m in methods:
                path = paths[m]
                row = path.iloc[min(k, len(path) - 1)]
                stopped = f"stop: {reasons[m]}" if k >= len(path) - 1 else None
                if arm:  # the arm's pose first: the reference view sees what the arm puts in its way
                    outside = outside_view(scene, cfg.robot, drawn, row)
                views.append(annotate(scene.render(pose_of(row)), segmenter, row, names.labels[m], stopped))
                if arm:
                    views.append(outside)
            frames.append(np.concatenate(views, axis=1))
    return frames


def write_gif(frames: list[np.ndarray], path: Path) -> Path:
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    with atomic_path(path) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], duration=FRAME_MS, loop=0)
    return path


def write_videos(cfg: RootConfig, run_dir: Path, trial_ids: list[int]) -> list[Path]:
    trials = pd.read_csv(run_dir / "trials.csv")
    trajectories = pd.read_csv(run_dir / "trajectories.csv")
    names = read_run_methods(run_dir)
    (run_dir / "videos").mkdir(exist_ok=True)
    return [write_gif(trial_frames(cfg, trials, trajectories, t, names), run_dir / "videos" / f"trial_{t:02d}.gif")
            for t in trial_ids]


def main(argv: list[str]) -> int:
    from omegaconf import OmegaConf


    from mts.pipeline.components import validated

    if not argv:
        print(__doc__.strip().splitlines()[-1].strip(), file=sys.stderr)
        return 2
    run_dir = Path(argv[0])
    try:
        config_file = run_dir / ".hydra" / "config.yaml"
        if not (config_file.exists() and (run_dir / "trajectories.csv").exists()):
            raise UserError(f"{run_dir} is not a series run folder (needs .hydra/config.yaml and trajectories.csv)")
        cfg = validated(OmegaConf.load(config_file))
        ids = [int(a) for a in argv[1:]] or list(cfg.evaluation.videos)
        for path in write_videos(cfg, run_dir, ids):
            print(path)
    except (UserError, ValueError) as err:
        print(f"mts: {err}", file=sys.stderr)
        return getattr(err, "exit_code", 2)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
