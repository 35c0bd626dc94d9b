"""The ResNet18 regressor and its Lightning training, on the tiny real dataset."""

import json
import math

import lightning as L
import pandas as pd
import pytest
import torch
from torchvision.models import resnet18

from command_line import run_command_line
from conftest import TINY_DATA, TINY_TRAIN, compose_config
from mts.experiments.finetune import run_finetune
from mts.models.checkpoint import load_regressor
from mts.models.data import (EpochShuffle, GradientDataModule, GradientImages, collate_shifted, load_images,
                             normalised_channels_last, shift_images)
from mts.models.module import GradientRegressionModule, regression_metrics
from mts.pipeline.training import ensure_model
from mts.pipeline.training_run import train_model
from mts.models.network import GradientRegressor, normalise


def _config(tiny_dataset, cache, *extra):
    return compose_config([*TINY_DATA, *TINY_TRAIN, "+experiment=finetune", f"train.dataset_dir={tiny_dataset}",
                           f"paths.cache_dir={cache}", *extra])


def test_one_epoch_writes_the_metrics_and_the_model_cache_is_reused(tiny_dataset, tmp_path):
    cfg = _config(tiny_dataset, tmp_path / "cache")
    out = tmp_path / "run"
    out.mkdir()
    run_finetune(cfg, out)
    metrics_csv = pd.read_csv(out / "csv" / "metrics.csv")
    assert metrics_csv["train/mse"].notna().any() and metrics_csv["val/mse"].notna().any()
    for name in ("checkpoints/best.ckpt", "checkpoints/last.ckpt", "fig3_loss.png", "fig3_loss.pdf"):
        assert (out / name).stat().st_size > 0, name
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["pretrained"] is False and metrics["precision"] in ("bf16-mixed", "32-true")
    assert metrics["train_images_per_s"] > 0 and {"val/r2_x", "val/median_cos"} <= set(metrics["final"])
    best, last = (torch.load(out / "checkpoints" / f"{n}.ckpt", weights_only=False) for n in ("best", "last"))
    assert "optimizer_states" not in best and "optimizer_states" in last  # best is for inference
    assert best["hyper_parameters"]["run_config"]["precision"] == metrics["precision"]
    model_dir, hit = ensure_model(cfg)
    assert hit and not list(model_dir.rglob("*.partial"))


def test_training_resumes_from_the_last_checkpoint(tiny_dataset, tmp_path):
    work = tmp_path / "work"
    one = _config(tiny_dataset, tmp_path, "train.epochs=1")
    train_model(one, tiny_dataset, "tiny", None, "32-true", work, threads=1)
    assert torch.get_num_threads() == 1  # the count its key holds, not this process's share
    first = pd.read_csv(work / "csv" / "metrics.csv")
    assert torch.are_deterministic_algorithms_enabled() and not torch.utils.deterministic.fill_uninitialized_memory
    train_model(_config(tiny_dataset, tmp_path, "train.epochs=2"), tiny_dataset, "tiny", None, "32-true", work)
    both = pd.read_csv(work / "csv" / "metrics.csv")
    assert sorted(both.epoch.unique()) == [0, 1]  # epoch 0 kept from the first run, epoch 1 added
    pd.testing.assert_frame_equal(both[both.epoch == 0].reset_index(drop=True), first, check_dtype=False)
    metrics = json.loads((work / "metrics.json").read_text())
    assert metrics["epochs"] == 2
    # The clock covers the whole training, the epoch before the resume included.
    epochs = json.loads((work / "epoch_times.json").read_text())
    assert sorted(epochs) == ["0", "1"] and epochs["0"]["images"] == epochs["1"]["images"] > 0
    assert metrics["wall_s"] >= epochs["0"]["wall_s"] + epochs["1"]["wall_s"]
    seconds = epochs["0"]["seconds"] + epochs["1"]["seconds"]
    assert metrics["train_images_per_s"] == pytest.approx(2 * epochs["0"]["images"] / seconds)


def test_last_checkpoint_is_the_final_epoch_when_validation_got_worse(tiny_dataset, tmp_path, monkeypatch):
    """best.ckpt keeps the lowest val/mse; last.ckpt is written every epoch, improved or not."""
    import mts.models.module as module

    worsening = iter([1.0, 2.0, 3.0])  # val/mse of epochs 0, 1, 2: only epoch 0 is the best
    real = module.regression_metrics
    monkeypatch.setattr(module, "regression_metrics", lambda p, t: {**real(p, t), "mse": next(worsening)})
    work = tmp_path / "work"
    train_model(_config(tiny_dataset, tmp_path, "train.epochs=3"), tiny_dataset, "tiny", None, "32-true", work)
    epoch_of = {name: torch.load(work / "checkpoints" / f"{name}.ckpt", weights_only=False)["epoch"]
                for name in ("best", "last")}
    assert epoch_of == {"best": 0, "last": 2}


def test_overfitting_a_handful_of_samples_cuts_the_loss_tenfold(tiny_dataset, tmp_path):
    L.seed_everything(0, workers=True, verbose=False)
    data = GradientDataModule(tiny_dataset, batch_size=6, image_size=64)
    module = GradientRegressionModule(GradientRegressor(), lr=1e-4, momentum=0.9, lr_decay_epoch=1000,
                                      lr_decay_factor=0.1)
    trainer = L.Trainer(max_epochs=50, overfit_batches=1, logger=L.pytorch.loggers.CSVLogger(tmp_path, "csv", ""),
                        enable_progress_bar=False, enable_checkpointing=False, enable_model_summary=False,
                        num_sanity_val_steps=0, limit_val_batches=0, deterministic=True)
    trainer.fit(module, datamodule=data)
    losses = pd.read_csv(tmp_path / "csv" / "metrics.csv")["train/mse"].dropna().to_numpy()
    assert losses[-1] < losses[0] / 10, losses[[0, -1]]


def test_checkpoint_reloads_with_the_same_predictions(tiny_dataset, tmp_path):
    cfg = _config(tiny_dataset, tmp_path / "cache")
    model_dir, _ = ensure_model(cfg)
    net, run_config = load_regressor(model_dir / "checkpoints" / "last.ckpt")
    data = GradientDataModule(tiny_dataset, batch_size=5, image_size=run_config["model"]["input_size"])
    data.setup()
    images, _ = next(iter(data.val_dataloader()))
    module = GradientRegressionModule.load_from_checkpoint(model_dir / "checkpoints" / "last.ckpt",
                                                           net=GradientRegressor(), weights_only=False)
    with torch.no_grad():
        torch.testing.assert_close(net(images), module.eval()(images), rtol=0, atol=0)
        again, _ = load_regressor(model_dir / "checkpoints" / "last.ckpt")
        torch.testing.assert_close(again(images), net(images), rtol=0, atol=0)


def test_local_imagenet_weights_are_loaded_and_recorded(tiny_dataset, tmp_path):
    weights = tmp_path / "resnet18-f37072fd.pth"
    torch.save(resnet18(weights=None).state_dict(), weights)
    cfg = _config(tiny_dataset, tmp_path / "cache", "model.pretrained=true", f"model.weights_path={weights}")
    model_dir, _ = ensure_model(cfg)
    assert json.loads((model_dir / "metrics.json").read_text())["pretrained"] is True


def test_metrics_and_jitter():
    target = torch.tensor([[1.0, 2.0, 3.0], [2.0, 0.0, 1.0], [0.0, 1.0, 5.0]])
    perfect = regression_metrics(target, target)
    assert perfect["mse"] == 0 and perfect["median_cos"] == pytest.approx(1.0)
    assert perfect["r2_x"] == pytest.approx(1.0) and perfect["r2_z"] == pytest.approx(1.0)
    assert regression_metrics(-target, target)["median_cos"] == pytest.approx(-1.0)
    constant_y = target.clone()
    constant_y[:, 1] = 0.5  # a target that does not vary: its R² is undefined, the others' are not
    r2 = regression_metrics(target, constant_y)
    assert math.isnan(r2["r2_y"]) and r2["r2_x"] == pytest.approx(1.0)
    image = torch.arange(2 * 3 * 5 * 5, dtype=torch.uint8).view(2, 3, 5, 5)
    shifted = shift_images(image, torch.tensor([1, 0]), torch.tensor([0, -2]))
    assert torch.equal(shifted[0, :, :, 1:], image[0, :, :, :-1])  # one pixel right
    assert torch.equal(shifted[1, :, :-2], image[1, :, 2:])  # two pixels up


def test_a_jittered_image_moves_its_orientation_targets_as_the_centring_rule_would():
    """deep_3dmts_full's drot targets follow a training image moved by whole pixels: each is the
    centring rule's rotation for the moved image (the real segmenter finds the moved fruit); the
    gradient and size targets stay, and a gradient-only network's targets have nothing to move."""
    import cv2
    import numpy as np

    from mts.control.orientation import centring_rotation
    from mts.models.targets import TARGET_SCALES, shift_response
    from mts.vision.segmentation import FruitSegmenter

    size, fov, gain = 128, np.deg2rad(60.0), 0.5
    segmenter = FruitSegmenter(compose_config([]).segmentation)
    image = np.full((size, size, 3), (60, 140, 50), np.uint8)  # leaf green
    cv2.circle(image, (70, 52), 12, (200, 20, 20), -1)  # a red fruit above right of centre

    def rotation(rgb):
        return centring_rotation(segmenter(rgb, None).centroid, size, fov, gain, 0.0)[:2]

    scales = torch.tensor(TARGET_SCALES)
    targets = torch.tensor([1.0, -2.0, 9.0, *rotation(image), 0.05]) * scales
    response = shift_response(6, size, fov, gain)
    for dx, dy in ((5, 0), (0, -7), (-9, 4)):
        shifted, moved = collate_shifted([(torch.from_numpy(image).permute(2, 0, 1), targets, dx, dy)], response)
        moved_image = np.ascontiguousarray(shifted[0].permute(1, 2, 0).numpy())
        assert np.abs(moved[0, 3:5].numpy() / 100 - rotation(moved_image)).max() < 1e-6, (dx, dy)
        assert abs(moved[0, 3] - targets[3]) + abs(moved[0, 4] - targets[4]) > 1.0  # they did move
        assert torch.equal(moved[0, [0, 1, 2, 5]], targets[[0, 1, 2, 5]])
    assert shift_response(3, size, fov, gain) is None


@pytest.mark.parametrize("jitter_px", [0, 3])
def test_batches_equal_the_uint8_images_shifted_then_normalised(tiny_dataset, jitter_px):
    """Normalising the dataset once gives the values of shifting and normalising each batch."""
    rows = pd.read_csv(tiny_dataset / "samples.csv")
    uint8 = load_images(tiny_dataset, rows.image.tolist(), 64)
    stored = normalised_channels_last(uint8)
    sampler = EpochShuffle(len(uint8), seed=7, jitter_px=jitter_px)
    items = list(sampler)
    dataset = GradientImages(stored, torch.zeros(len(uint8), 3))
    batch, _ = collate_shifted([dataset[item] for item in items])
    order = torch.tensor([i for i, _, _ in items])
    dx, dy = torch.tensor([x for _, x, _ in items]), torch.tensor([y for _, _, y in items])
    assert bool(dx.abs().max() <= jitter_px) and (bool(dx.any() or dy.any()) == bool(jitter_px))
    expected = normalise(shift_images(uint8[order], dx, dy))
    assert torch.equal(batch, expected)
    assert batch.is_contiguous(memory_format=torch.channels_last)


@pytest.mark.parametrize("override, key", [
    ("train.batch_size=0", "train.batch_size"),
    ("train.lr=0", "train.lr"),
    ("train.lr=-1e-5", "train.lr"),
    ("train.dataset_dir=/nonexistent/dataset", "train.dataset_dir"),
    ("model.pretrained=true", "model.pretrained"),
])
def test_bad_training_values_fail_before_training(tmp_path, override, key):
    result = run_command_line(tmp_path, ["+experiment=finetune", override, f"paths.cache_dir={tmp_path}/cache",
                                         f"model.weights_path={tmp_path}/none.pth"])
    assert result.returncode == 2
    message = result.stderr.strip()
    assert "\n" not in message and key in message, message
    assert list(tmp_path.iterdir()) == []


def test_the_data_order_is_a_function_of_seed_and_epoch_alone():
    sampler = EpochShuffle(50, seed=3, jitter_px=4)
    epochs = []
    for epoch in (0, 1, 2):
        sampler.set_epoch(epoch)
        epochs.append(list(sampler))
    assert epochs[0] != epochs[1] != epochs[2]  # a new order and new shifts every epoch
    assert sorted(i for i, _, _ in epochs[1]) == list(range(50))
    again = EpochShuffle(50, seed=3, jitter_px=4)
    again.set_epoch(1)
    assert list(again) == epochs[1] == list(again)  # no state carried from one pass to the next


def test_precast_weights_give_autocasts_outputs_bit_for_bit(tiny_dataset, tmp_path):
    from mts.models.predictor import precast_for_autocast

    model_dir, _ = ensure_model(_config(tiny_dataset, tmp_path / "cache"))
    net, run_config = load_regressor(model_dir / "checkpoints" / "best.ckpt")
    net = net.to(memory_format=torch.channels_last)
    data = GradientDataModule(tiny_dataset, batch_size=1, image_size=run_config["model"]["input_size"])
    data.setup()
    images = [batch[0] for _, batch in zip(range(4), data.val_dataloader())]
    with torch.inference_mode(), torch.autocast("cpu", dtype=torch.bfloat16):
        plain = [net(image).float() for image in images]
        precast_for_autocast(net, torch.bfloat16)
        assert net.backbone.fc.weight.dtype == torch.bfloat16 and net.backbone.bn1.weight.dtype == torch.float32
        for image, expected in zip(images, plain):
            assert torch.equal(net(image).float(), expected)


def test_a_resumed_clock_takes_back_the_epochs_its_checkpoint_holds(tmp_path):
    """TrainTimer's record: the epochs before the checkpoint's are kept, a later one (written just
    before a kill, its checkpoint not) is dropped and timed again; a training found complete
    takes back every epoch."""
    from types import SimpleNamespace

    from mts.models.callbacks import TrainTimer

    record = tmp_path / "epoch_times.json"
    record.write_text(json.dumps({n: {"images": 10, "seconds": 1.0 + n, "wall_s": 2.0 + n} for n in range(3)}))
    timer = TrainTimer(record=record)
    timer.on_train_start(SimpleNamespace(current_epoch=2), None)  # resumed from epoch 1's last.ckpt
    assert sorted(timer.epochs) == [0, 1] and timer.earlier_wall_s == 2.0 + 3.0
    assert timer.images == 20 and timer.seconds == 1.0 + 2.0
    complete = TrainTimer(record=record)
    complete.on_fit_end(SimpleNamespace(current_epoch=3), None)  # no epoch ran: on_train_start never came
    assert sorted(complete.epochs) == [0, 1, 2] and complete.earlier_wall_s == 9.0
