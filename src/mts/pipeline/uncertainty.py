"""The hybrid controller's uncertainty: fitted on its network's training split, its fallback
threshold set on the validation split, before any trial (the study that measures one estimator
against the other: mts.pipeline.uncertainty_study).

Estimators, each a method file's `prepare` hook: a last-layer Laplace approximation
(mts.models.laplace) on the network's 512 head features (`laplace_for`: no retraining, one matrix
product a step), or a deep ensemble of the network and the same recipe trained with other seeds
(`ensemble_for`: 1 - |mean of the members' unit gradients|, a forward per member a step). The
error they are judged by is the cosine error of the predicted gradient, e = 1 - cos(predicted,
array's), on the validation views. `ensemble_steps_for` measures the same ensemble in millimetres
of the step instead: the members' disagreement about where the step lands, and the network's
step error against the array's, so that short steps near the best view, whose direction is
uncertain and harmless, are trusted.

Threshold rule: sort the validation views by uncertainty; for q = 0.75, 0.80, ..., 0.95 take the
views above the q-quantile; the threshold is the quantile of the first q whose views have a mean
cosine error of at least `error_tolerance`. So the hybrid falls back on the views where the
network is, on average, wrong by more than the tolerance, and on at most a quarter of the
validation views; if no q qualifies it never falls back.
"""

from __future__ import annotations

import io
import json
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from mts.core.checks import ConfigError
from mts.core.errors import UserError
from mts.core.files import write_bytes, write_text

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
    quantile: float | None  # the validation quantile it sits at
    spearman: float  # rank correlation of uncertainty and cosine error on validation
    validation_fallback: float  # share of the validation views above the threshold

    def record(self) -> dict:
        """What settings.json keeps of it."""
        return {"estimator": type(self).__name__, "threshold": self.threshold, "quantile": self.quantile,
                "spearman": self.spearman, "validation_fallback": self.validation_fallback}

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
        common = {k: fields[k] for k in ("threshold", "quantile", "spearman", "validation_fallback")}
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


def split_outputs(checkpoint: Path, dataset_dir: Path, split: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The network's gradients and head features on one split, and the split's true gradients."""
    import torch

    from mts.models.checkpoint import load_regressor
    from mts.models.data import TARGETS, load_images, read_samples
    from mts.models.network import normalise

    from mts.models.predictor import INFERENCE_THREADS, intra_op_threads

    net, run_config = load_regressor(checkpoint)
    samples = read_samples(dataset_dir / "samples.csv", ("split", "image", *TARGETS[:3]))
    rows = samples[samples.split == split]
    images = load_images(dataset_dir, rows.image.tolist(), run_config["model"]["input_size"])
    grads, features = [], []
    # One thread, as the servo's forward: the threshold must not depend on the cores.
    with torch.inference_mode(), intra_op_threads(INFERENCE_THREADS):
        for start in range(0, len(images), 64):
            batch = normalise(images[start:start + 64]).contiguous(memory_format=torch.channels_last)
            phi = net.features(batch)
            grads.append(net.backbone.fc(phi)[:, :3].double().numpy())
            features.append(phi.double().numpy())
    return np.vstack(grads), np.vstack(features), rows[list(TARGETS[:3])].to_numpy(float)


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


def calibrate(checkpoint: Path, dataset_dir: Path, tolerance: float, prior: float = 1.0) -> Calibration:
    _, train_features, _ = split_outputs(checkpoint, dataset_dir, "train")
    grads, features, true = split_outputs(checkpoint, dataset_dir, "val")
    return laplace_calibration(train_features, features, cosine_error(grads, true), tolerance, prior)


def validation_gradients(checkpoint: Path, members: list[Path], dataset_dir: Path) -> tuple[list[np.ndarray],
                                                                                              np.ndarray]:
    """Every member's gradients on the validation views, the network's first, and the true ones."""
    grads, _, true = split_outputs(checkpoint, dataset_dir, "val")
    return [grads, *(split_outputs(m, dataset_dir, "val")[0] for m in members)], true


def calibrate_ensemble(checkpoint: Path, members: list[Path], dataset_dir: Path, tolerance: float) -> Calibration:
    gradients, true = validation_gradients(checkpoint, members, dataset_dir)
    return ensemble_calibration(ensemble_spread(gradients), cosine_error(gradients[0], true), tolerance, members)


def calibrate_ensemble_steps(checkpoint: Path, members: list[Path], dataset_dir: Path, tolerance_mm: float,
                             step_gain: float) -> EnsembleStepCalibration:
    gradients, true = validation_gradients(checkpoint, members, dataset_dir)
    fit = fitted_threshold(ensemble_step_spread(gradients, step_gain), step_error(gradients[0], true, step_gain),
                           tolerance_mm)
    return EnsembleStepCalibration(*fit, tuple(str(m) for m in members), step_gain)


def _trained_on(cfg, spec, checkpoint: Path) -> Path:
    from mts.models.checkpoint import load_regressor

    fingerprint = load_regressor(checkpoint)[1]["dataset_fingerprint"]
    dataset_dir = Path(cfg.paths.cache_dir) / "datasets" / fingerprint
    if not (dataset_dir / "samples.csv").is_file():
        raise UserError(f"method {spec.name}: the dataset {dataset_dir} its network was trained on is not in the "
                        "cache, so its uncertainty cannot be calibrated")
    return dataset_dir


def laplace_for(cfg, spec, checkpoint: Path) -> Calibration:
    """A method file's `prepare` hook: a last-layer Laplace fit of the hybrid's network and its
    threshold, on the dataset it was trained on (from the cache)."""
    return calibrate(checkpoint, _trained_on(cfg, spec, checkpoint), float(spec.node["error_tolerance"]))


laplace_for.check = lambda cfg, spec: require_key(spec, "error_tolerance")


def check_ensemble(cfg, spec) -> None:
    """ensemble_for's own check, run with the method file before anything (a `prepare` hook's
    `check`, mts.config.methods): the other members need train.seed values of their own, each
    once and none the first member's, or the ensemble holds one network twice and never doubts."""
    from mts.config.methods import recipe_changes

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
    return calibrate_ensemble(checkpoint, ensemble_members(cfg, spec), _trained_on(cfg, spec, checkpoint),
                              float(spec.node["error_tolerance"]))


def ensemble_steps_for(cfg, spec, checkpoint: Path) -> Calibration:
    """A method file's `prepare` hook: the same ensemble, its disagreement and the network's error
    both in millimetres of the step (controller.step_gain), its threshold where the steps above
    it miss the array's by `step_tolerance_mm` on average."""
    return calibrate_ensemble_steps(checkpoint, ensemble_members(cfg, spec), _trained_on(cfg, spec, checkpoint),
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
