"""What the nine-camera array measures where the CNN went, and what the CNN predicts past the
baseline's best view: the evidence for why Deep-3DMTS can run past it (docs/overshoot.md).

Two tables from a finished series run, rendered afterwards from its recorded poses, so the run
itself is untouched:
- array_at_deep_poses.csv: at every recorded Deep-3DMTS pose, the CNN's gradient (from
  trajectories.csv) beside the array's, measured there by 3DMTS's own estimator;
- past_optimum.csv: from the baseline's final pose (its best view), the camera moved along its
  optical axis from -3 to +6 cm; at each point the fruit size, the array's gradient and the CNN's.
Gradients are in the camera frame (z forward): a positive z component drives the camera on.

    python -m mts.pipeline.array_probe RUN_DIR
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from mts.analysis.run_methods import RunMethodNames, from_settings
from mts.config.schema import RootConfig
from mts.config.setting import evaluation_setting
from mts.control.episode import StepRecord, observe_at
from mts.control.methods import array_source
from mts.core.errors import UserError
from mts.core.files import write_csv
from mts.geometry import Pose
from mts.pipeline.videos import pose_of
from mts.sim.scenarios import scene_for_seed

RAY_CM = np.arange(-3.0, 6.5, 0.5)  # camera displacement along its optical axis from the best view


def _observed(cfg: RootConfig, scene, source, pose: Pose) -> tuple[StepRecord, np.ndarray]:
    """The array's record at `pose` (its reference image kept) and its gradient, NaN where the
    fruit was lost."""
    record = observe_at(scene.render, source, pose, 0, cfg.controller, cfg.camera, keep_image=True).record
    return record, record.grad if record.grad is not None else np.full(3, np.nan)


def _row(prefix: str, grad: np.ndarray) -> dict:
    return {f"{prefix}_x": grad[0], f"{prefix}_y": grad[1], f"{prefix}_z": grad[2],
            f"{prefix}_norm": float(np.linalg.norm(grad))}


def probe_run(cfg: RootConfig, run_dir: Path, predict, names: RunMethodNames) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The probes along the studied method's trajectories (Deep-3DMTS by default) and from the
    reference's end poses."""
    trials = pd.read_csv(run_dir / "trials.csv")
    paths = pd.read_csv(run_dir / "trajectories.csv")
    setting = evaluation_setting(cfg)
    source = array_source(cfg, setting.segmentation)
    at_deep, ray = [], []
    for trial in tqdm(sorted(trials.trial.unique()), desc="probed trials", unit="trial", disable=not cfg.progress):
        rows = trials[trials.trial == trial].set_index("method")
        deep = paths[(paths.trial == trial) & (paths.method == names.studied)].sort_values("step")
        base_end = paths[(paths.trial == trial) & (paths.method == names.reference)].sort_values("step").iloc[-1]
        with scene_for_seed(setting, int(rows.scene_seed.iloc[0])) as scene:
            for row in deep.itertuples():
                _, grad = _observed(cfg, scene, source, pose_of(row))
                at_deep.append({"trial": trial, "step": row.step, "fruit_size": row.fruit_size,
                                "stop_reason": rows.loc[names.studied, "stop_reason"],
                                **_row("cnn", np.array([row.grad_x, row.grad_y, row.grad_z])), **_row("array", grad)})
            best = pose_of(base_end)
            for d in RAY_CM:
                pose = best.moved(np.array([0.0, 0.0, d / 100]), np.zeros(3))
                record, grad = _observed(cfg, scene, source, pose)
                cnn, _ = predict(record.image)  # the reference camera's view, rendered once
                ray.append({"trial": trial, "offset_cm": d, "fruit_size": record.fruit_size, **_row("array", grad),
                            **_row("cnn", cnn)})
    return pd.DataFrame(at_deep), pd.DataFrame(ray)


def main(argv: list[str]) -> int:
    from omegaconf import OmegaConf


    from mts.pipeline.components import validated
    from mts.models.predictor import CnnPredictor

    if len(argv) != 1:
        print(__doc__.strip().splitlines()[-1].strip(), file=sys.stderr)
        return 2
    run_dir = Path(argv[0])
    try:
        if not ((run_dir / ".hydra" / "config.yaml").exists() and (run_dir / "settings.json").exists()):
            raise UserError(f"{run_dir} is not a series run folder (needs .hydra/config.yaml and settings.json)")
        cfg = validated(OmegaConf.load(run_dir / ".hydra" / "config.yaml"))
        settings = json.loads((run_dir / "settings.json").read_text())
        names = from_settings(settings, str(run_dir / "settings.json"))
        if names.studied not in settings["models"]:
            raise UserError(f"{run_dir}: its studied method {names.studied} has no network to probe")
        checkpoint = Path(settings["models"][names.studied]["checkpoint"])
        at_deep, ray = probe_run(cfg, run_dir, CnnPredictor(checkpoint, "cpu"), names)
    except UserError as err:
        print(f"mts: {err}", file=sys.stderr)
        return err.exit_code
    write_csv(at_deep, run_dir / "array_at_deep_poses.csv")
    write_csv(ray, run_dir / "past_optimum.csv")
    print(run_dir / "array_at_deep_poses.csv")
    print(run_dir / "past_optimum.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
