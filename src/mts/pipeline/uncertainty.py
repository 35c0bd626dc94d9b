"""The hybrid controller's uncertainty: fitted on its network's training split, its fallback
threshold set on calibration paths, before any trial (the study that measures one estimator
against the other on a validation split: mts.pipeline.uncertainty_study).

Estimators, each a method file's `prepare` hook: a last-layer Laplace approximation
(mts.models.laplace) on the network's 512 head features (`laplace_for`: no retraining, one matrix
product a step), or a deep ensemble of the network and the same recipe trained with other seeds
(`ensemble_for`: 1 - |mean of the members' unit gradients|, a forward per member a step). The
error they are judged by is the cosine error of the predicted gradient, e = 1 - cos(predicted,
array's), on the calibration views. `ensemble_steps_for` measures the same ensemble in millimetres
of the step instead: the members' disagreement about where the step lands, and the network's
step error against the array's, so that short steps near the best view, whose direction is
uncertain and harmless, are trusted.

Calibration views (`calibration_views`): every step of 3DMTS's paths on `calibration_trajectories`
fresh scenes from scene seed `calibration_seed`, drawn as the trials draw them (the evaluation's
scene, start offset and segmentation), so that they are the views a servo visits, as often as it
visits them. Neither the training data's validation split (split by sample: its views sit
between training views of the same trajectories, where the members agree more than on a new
scene) nor the training data's sampling of fresh scenes (weighted to the best view and past it)
is (docs/methods.md, 2026-12-24 and 2026-12-25).

Threshold rule: sort the calibration views by uncertainty; for q = 0.75, 0.80, ..., 0.95 take the
views above the q-quantile; the threshold is the quantile of the first q whose views have a mean
error of at least the tolerance. So the hybrid falls back on the views where the network is, on
average, wrong by more than the tolerance, and on at most a quarter of the calibration views; if
no q qualifies it never falls back.
"""

from __future__ import annotations

import io
import json
import logging
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from mts.core.checks import ConfigError, require
from mts.core.errors import UserError
from mts.core.files import write_bytes, write_text
from mts.models.targets import TARGETS

log = logging.getLogger(__name__)

GRADIENT = TARGETS[:3]  # the array's gradient, the columns every dataset file names it by
QUANTILES = (0.75, 0.80, 0.85, 0.90, 0.95)


def beside(path: Path, suffix: str) -> Path:
    """`path` with `suffix` appended: a method's name may hold a dot (hybrid_tol0.05), which
    with_suffix would cut, so that two methods' calibrations shared one file."""
    return path.with_name(path.name + suffix)


@dataclass(frozen=True)
class Calibration:
    """A fitted estimator and its threshold. `estimator(predictor, device)` gives the servo's
    step function: rgb -> (outputs, uncertainty, seconds per stage)."""

    threshold: float  # fall back where the uncertainty exceeds this (inf: never)
    quantile: float | None  # the calibration views' quantile it sits at
    spearman: float  # rank correlation of uncertainty and error on the calibration views
    calibration_fallback: float  # share of the calibration views above the threshold

    def record(self) -> dict:
        """What settings.json keeps of it."""
        return {"estimator": type(self).__name__, "threshold": self.threshold, "quantile": self.quantile,
                "spearman": self.spearman, "calibration_fallback": self.calibration_fallback}

    def write(self, path: Path) -> None:
        """`path`.json (and the estimator's arrays in `path`.npz): what trial workers read back
        (read_calibration) from the run folder, so they get the fit without refitting it."""
        write_text(json.dumps({**self.record(), **self._own()}, indent=2) + "\n", beside(path, ".json"))

    def _own(self) -> dict:
        return {}


@dataclass(frozen=True)
class LaplaceCalibration(Calibration):
    laplace: object = None  # mts.models.laplace.LastLayerLaplace

    def write(self, path: Path) -> None:
        super().write(path)
        buffer = io.BytesIO()
        np.savez(buffer, covariance=self.laplace.covariance)
        write_bytes(buffer.getvalue(), beside(path, ".npz"))

    def estimator(self, predictor, device: str):
        def predict(rgb):
            out, features, stages = predictor.with_features(rgb)
            t0 = time.perf_counter()
            return out, self.laplace.uncertainty(features), {**stages, "uncertainty": time.perf_counter() - t0}
        return predict


@dataclass(frozen=True)
class EnsembleCalibration(Calibration):
    members: tuple[str, ...] = ()  # the other members' checkpoints (same recipe, other training seeds)

    def _own(self) -> dict:
        return {"members": list(self.members)}

    @property
    def checkpoints(self) -> tuple[str, ...]:
        """The networks it steers by besides the method's own (their training seeds are the run's to avoid)."""
        return self.members

    def spread(self, gradients: list[np.ndarray]) -> np.ndarray:
        return ensemble_spread(gradients)

    def estimator(self, predictor, device: str):
        from mts.models.predictor import CnnPredictor

        others = [CnnPredictor(Path(m), device) for m in self.members]

        def predict(rgb):
            out, stages = predictor(rgb)
            t0 = time.perf_counter()
            spread = self.spread([out[None, :3], *(member(rgb)[0][None, :3] for member in others)])
            return out, float(spread[0]), {**stages, "uncertainty": time.perf_counter() - t0}
        return predict


@dataclass(frozen=True)
class EnsembleStepCalibration(EnsembleCalibration):
    """The ensemble's disagreement about the step, not the direction (ensemble_step_spread)."""

    step_gain: float = 0.0  # controller.step_gain, m per 1/m: the step is step_gain * gradient

    def _own(self) -> dict:
        return {**super()._own(), "step_gain": self.step_gain}

    def spread(self, gradients: list[np.ndarray]) -> np.ndarray:
        return ensemble_step_spread(gradients, self.step_gain)


def read_calibration(path: Path) -> Calibration:
    """A calibration that `Calibration.write` wrote at `path` (the method files' `read_prepared`).
    Data only: JSON and arrays, no pickles; anything else is a one-line error."""
    from mts.models.laplace import LastLayerLaplace

    def bad(why: str) -> UserError:
        return UserError(f"{path}: not a calibration written by the run ({why})")

    try:
        fields = json.loads(beside(path, ".json").read_text())
        common = {k: fields[k] for k in ("threshold", "quantile", "spearman", "calibration_fallback")}
        for key, value in common.items():  # a wrong type would fail only inside a trial
            if not (isinstance(value, (int, float)) and not isinstance(value, bool)
                    or value is None and key in ("quantile", "spearman")):
                raise bad(f"{key} is {value!r}, not a number")
        if fields["estimator"] in ("EnsembleCalibration", "EnsembleStepCalibration"):
            return _read_ensemble(fields, common, bad)
        if fields["estimator"] == "LaplaceCalibration":
            with np.load(beside(path, ".npz"), allow_pickle=False) as arrays:
                covariance = arrays["covariance"]
            if covariance.ndim != 2 or covariance.shape[0] != covariance.shape[1] or covariance.dtype.kind != "f":
                raise bad(f"covariance is {covariance.dtype} {covariance.shape}, not a square float matrix")
            return LaplaceCalibration(**common, laplace=LastLayerLaplace(covariance))
    except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile) as err:
        raise bad(f"{type(err).__name__}: {err}") from None
    raise bad(f"estimator {fields['estimator']!r}")


def _read_ensemble(fields: dict, common: dict, bad) -> EnsembleCalibration:
    if not all(isinstance(m, str) for m in fields["members"]):
        raise bad("members must be checkpoint paths")
    if fields["estimator"] == "EnsembleCalibration":
        return EnsembleCalibration(**common, members=tuple(fields["members"]))
    gain = fields["step_gain"]
    if not (isinstance(gain, (int, float)) and not isinstance(gain, bool) and gain > 0):
        raise bad(f"step_gain is {gain!r}, not a positive number")
    return EnsembleStepCalibration(**common, members=tuple(fields["members"]), step_gain=float(gain))


def network_outputs(checkpoint: Path, dataset_dir: Path, images: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """The network's gradients and head features on the images (paths in `dataset_dir`)."""
    import torch

    from mts.models.checkpoint import load_regressor
    from mts.models.data import load_images
    from mts.models.network import normalise
    from mts.models.predictor import INFERENCE_THREADS, intra_op_threads

    net, run_config = load_regressor(checkpoint)
    pixels = load_images(dataset_dir, images, run_config["model"]["input_size"])
    grads, features = [], []
    # One thread, as the servo's forward: the threshold must not depend on the cores.
    with torch.inference_mode(), intra_op_threads(INFERENCE_THREADS):
        for start in range(0, len(pixels), 64):
            batch = normalise(pixels[start:start + 64]).contiguous(memory_format=torch.channels_last)
            phi = net.features(batch)
            grads.append(net.backbone.fc(phi)[:, :3].double().numpy())
            features.append(phi.double().numpy())
    return np.vstack(grads), np.vstack(features)


def split_outputs(checkpoint: Path, dataset_dir: Path, split: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The network's gradients and head features on one split, and the split's true gradients."""
    from mts.models.data import read_samples

    samples = read_samples(dataset_dir / "samples.csv", ("split", "image", *GRADIENT))
    rows = samples[samples.split == split]
    return *network_outputs(checkpoint, dataset_dir, rows.image.tolist()), rows[list(GRADIENT)].to_numpy(float)


def path_views(views_dir: Path) -> pd.DataFrame:
    """Every step of a dataset's 3DMTS paths (its trajectories.csv) where the array measured a
    gradient, or one line naming what the file lacks."""
    path = views_dir / "trajectories.csv"
    try:
        steps = pd.read_csv(path)
    except (OSError, ValueError) as err:
        raise UserError(f"cannot read {path}: {str(err).splitlines()[0]}") from None
    missing = [c for c in ("image", *GRADIENT) if c not in steps.columns]
    if missing:
        raise UserError(f"{path} lacks the column(s) {', '.join(missing)}")
    measured = steps[np.isfinite(steps[list(GRADIENT)].to_numpy(float)).all(axis=1)]
    if measured.empty:
        raise UserError(f"{path} has no step with a measured gradient to calibrate on")
    return measured


def path_outputs(checkpoint: Path, views_dir: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The network's gradients and head features on every path step of `views_dir`, and the
    array's gradients there."""
    steps = path_views(views_dir)
    return *network_outputs(checkpoint, views_dir, steps.image.tolist()), steps[list(GRADIENT)].to_numpy(float)


def cosine_error(pred: np.ndarray, true: np.ndarray) -> np.ndarray:
    norms = np.linalg.norm(pred, axis=1) * np.linalg.norm(true, axis=1)
    return 1.0 - np.einsum("ij,ij->i", pred, true) / np.maximum(norms, 1e-12)


def threshold_by_rule(uncertainty: np.ndarray, error: np.ndarray, tolerance: float) -> tuple[float, float | None]:
    for q in QUANTILES:
        level = float(np.quantile(uncertainty, q))
        above = uncertainty > level
        if above.any() and float(error[above].mean()) >= tolerance:
            return level, q
    return float("inf"), None


def step_error(pred: np.ndarray, true: np.ndarray, step_gain: float) -> np.ndarray:
    """How far the predicted gradient's step lands from the array's, mm: step_gain * |pred - true|."""
    return 1000.0 * step_gain * np.linalg.norm(pred - true, axis=1)


def spearman(a: np.ndarray, b: np.ndarray) -> float:
    return float(pd.Series(a).corr(pd.Series(b), method="spearman"))


def fitted_threshold(uncertainty: np.ndarray, error: np.ndarray, tolerance: float) -> tuple:
    """(threshold, quantile, Spearman rho, share of the views above the threshold): what every
    calibration records, by the threshold rule."""
    threshold, quantile = threshold_by_rule(uncertainty, error, tolerance)
    return threshold, quantile, spearman(uncertainty, error), float((uncertainty > threshold).mean())


def laplace_calibration(train_features: np.ndarray, val_features: np.ndarray, error: np.ndarray, tolerance: float,
                        prior: float = 1.0) -> LaplaceCalibration:
    from mts.models.laplace import fit_last_layer_laplace

    laplace = fit_last_layer_laplace(train_features, prior)
    return LaplaceCalibration(*fitted_threshold(laplace.uncertainty(val_features), error, tolerance), laplace)


def ensemble_calibration(spread: np.ndarray, error: np.ndarray, tolerance: float,
                         members: list[Path]) -> EnsembleCalibration:
    return EnsembleCalibration(*fitted_threshold(spread, error, tolerance), tuple(str(m) for m in members))


def calibrate(checkpoint: Path, dataset_dir: Path, views_dir: Path, tolerance: float,
              prior: float = 1.0) -> Calibration:
    """The Laplace fit on `dataset_dir`'s training split, its threshold on `views_dir`'s path steps."""
    _, train_features, _ = split_outputs(checkpoint, dataset_dir, "train")
    grads, features, true = path_outputs(checkpoint, views_dir)
    return laplace_calibration(train_features, features, cosine_error(grads, true), tolerance, prior)


def calibration_gradients(checkpoint: Path, members: list[Path], views_dir: Path) -> tuple[list[np.ndarray],
                                                                                           np.ndarray]:
    """Every member's gradients on the path steps of `views_dir`, the network's first, and the array's."""
    steps = path_views(views_dir)  # read once for every member
    images = steps.image.tolist()
    return ([network_outputs(m, views_dir, images)[0] for m in (checkpoint, *members)],
            steps[list(GRADIENT)].to_numpy(float))


def calibrate_ensemble(checkpoint: Path, members: list[Path], views_dir: Path, tolerance: float) -> Calibration:
    gradients, true = calibration_gradients(checkpoint, members, views_dir)
    return ensemble_calibration(ensemble_spread(gradients), cosine_error(gradients[0], true), tolerance, members)


def calibrate_ensemble_steps(checkpoint: Path, members: list[Path], views_dir: Path, tolerance_mm: float,
                             step_gain: float) -> EnsembleStepCalibration:
    gradients, true = calibration_gradients(checkpoint, members, views_dir)
    fit = fitted_threshold(ensemble_step_spread(gradients, step_gain), step_error(gradients[0], true, step_gain),
                           tolerance_mm)
    return EnsembleStepCalibration(*fit, tuple(str(m) for m in members), step_gain)


def check_calibration(cfg, spec) -> None:
    """The calibration scenes' seeds off the training data's and the trials' (each a span of
    trials.max_candidates candidate seeds), before anything is built: a member that trained on a
    calibration scene, or a trial on one, would make the threshold too trusting."""
    first, span = int(spec.node["calibration_seed"]), cfg.trials.max_candidates
    for other, key in ((cfg.dataset.seed, "dataset.seed"), (cfg.trials.seed, "trials.seed")):
        require(first + span <= other or other + span <= first, f"method.{spec.name}.calibration_seed", first,
                f"its candidate seeds [{first}, {first + span}) reach {key}'s [{other}, {other + span}) "
                "(trials.max_candidates wide): the calibration scenes must be fresh")


def calibration_config(cfg, spec):
    """The run's config with the calibration paths as its dataset: 3DMTS on `calibration_trajectories`
    scenes from seed `calibration_seed`, drawn in the evaluation's scene from its start offset and
    servoed with its segmentation, as the trials will be (the training data's other keys kept)."""
    from dataclasses import replace

    from mts.config.setting import evaluation_setting

    setting = evaluation_setting(cfg)
    views = replace(cfg.dataset, seed=int(spec.node["calibration_seed"]),
                    n_trajectories=int(spec.node["calibration_trajectories"]),
                    scene=replace(setting.scene, start_offset=list(setting.start_offset)),
                    segmentation=setting.segmentation)
    return replace(cfg, dataset=views)


def calibration_views(cfg, spec) -> Path:
    """The calibration paths' dataset folder (cached like any dataset)."""
    from mts.pipeline.dataset import ensure_dataset

    folder, hit = ensure_dataset(calibration_config(cfg, spec))
    log.info("method %s: calibration paths %s (%s)", spec.name, folder, "cache hit" if hit else "built")
    return folder


def _trained_on(cfg, spec, checkpoint: Path) -> Path:
    from mts.models.checkpoint import load_regressor

    fingerprint = load_regressor(checkpoint)[1]["dataset_fingerprint"]
    dataset_dir = Path(cfg.paths.cache_dir) / "datasets" / fingerprint
    if not (dataset_dir / "samples.csv").is_file():
        raise UserError(f"method {spec.name}: the dataset {dataset_dir} its network was trained on is not in the "
                        "cache, so its uncertainty cannot be calibrated")
    return dataset_dir


def laplace_for(cfg, spec, checkpoint: Path) -> Calibration:
    """A method file's `prepare` hook: a last-layer Laplace fit of the hybrid's network on the
    dataset it was trained on (from the cache), its threshold on the calibration paths."""
    return calibrate(checkpoint, _trained_on(cfg, spec, checkpoint), calibration_views(cfg, spec),
                     float(spec.node["error_tolerance"]))


def check_laplace(cfg, spec) -> None:
    check_calibration(cfg, spec)
    require_key(spec, "error_tolerance")


laplace_for.check = check_laplace  # read with the method file, before anything is built


def check_ensemble(cfg, spec) -> None:
    """ensemble_for's own check, run with the method file before anything (a `prepare` hook's
    `check`, mts.config.methods): the other members need train.seed values of their own, each
    once and none the first member's, or the ensemble holds one network twice and never doubts;
    and the calibration scenes fresh (check_calibration)."""
    from mts.config.methods import recipe_changes

    check_calibration(cfg, spec)
    seeds = spec.node.get("ensemble_seeds")  # its type was checked with the file (hybrid_method's annotation)
    first = recipe_changes(spec.node, cfg, f"method.{spec.name}").get("train", {}).get("seed", cfg.train.seed)
    if seeds is None or len(set(seeds)) < len(seeds) or first in seeds:
        raise ConfigError(f"method.{spec.name}.ensemble_seeds={seeds!r} is invalid: the ensemble needs train.seed "
                          f"values of their own, each once and none the first member's ({first})")


def ensemble_members(cfg, spec) -> list[Path]:
    """The other members' checkpoints: the same recipe trained with the training seeds
    `ensemble_seeds` (cached like any model; trained here if not yet)."""
    from dataclasses import replace

    from mts.pipeline.methods import recipe_config
    from mts.pipeline.training import ensure_model

    base = recipe_config(cfg, spec)
    return [ensure_model(replace(base, train=replace(base.train, seed=seed)))[0] / "checkpoints" / "best.ckpt"
            for seed in spec.node["ensemble_seeds"]]


def ensemble_for(cfg, spec, checkpoint: Path) -> Calibration:
    """A method file's `prepare` hook: a deep ensemble of the hybrid's network and the members
    (ensemble_members), and its threshold on the spread of their directions."""
    return calibrate_ensemble(checkpoint, ensemble_members(cfg, spec), calibration_views(cfg, spec),
                              float(spec.node["error_tolerance"]))


def ensemble_steps_for(cfg, spec, checkpoint: Path) -> Calibration:
    """A method file's `prepare` hook: the same ensemble, its disagreement and the network's error
    both in millimetres of the step (controller.step_gain), its threshold where the steps above
    it miss the array's by `step_tolerance_mm` on average."""
    return calibrate_ensemble_steps(checkpoint, ensemble_members(cfg, spec), calibration_views(cfg, spec),
                                    float(spec.node["step_tolerance_mm"]), cfg.controller.step_gain)


def require_key(spec, key: str):
    """A tolerance the hook reads, required by its load-time check: the factory lets each
    estimator's file carry only its own."""
    value = spec.node.get(key)
    if value is None:
        raise ConfigError(f"method.{spec.name}.{key} is missing: {spec.prepare} needs it")
    return value


def check_ensemble_steps(cfg, spec) -> None:
    check_ensemble(cfg, spec)
    require_key(spec, "step_tolerance_mm")


def check_ensemble_direction(cfg, spec) -> None:
    check_ensemble(cfg, spec)
    require_key(spec, "error_tolerance")


ensemble_for.check = check_ensemble_direction  # read with the method file, before the networks train
ensemble_steps_for.check = check_ensemble_steps


def ensemble_step_spread(gradients: list[np.ndarray], step_gain: float) -> np.ndarray:
    """The members' disagreement about the step, mm: step_gain times the RMS distance of their
    gradients from their mean. Unlike the spread of directions it is small wherever every
    member's step is short, as near the best view, however their directions differ."""
    stack = np.stack(gradients)  # member, view, component
    return 1000.0 * step_gain * np.sqrt(((stack - stack.mean(axis=0)) ** 2).sum(axis=2).mean(axis=0))


def ensemble_spread(gradients: list[np.ndarray]) -> np.ndarray:
    """1 - |mean of the members' unit gradients|: 0 when they agree in direction, up to 1."""
    units = [g / np.maximum(np.linalg.norm(g, axis=1, keepdims=True), 1e-12) for g in gradients]
    return 1.0 - np.linalg.norm(np.mean(units, axis=0), axis=1)
