"""A training killed with SIGKILL in the middle of an epoch and rerun ends exactly where an
uninterrupted training does: the same weights, the same metrics.csv bytes. The killed training
is a command line; the uninterrupted one and the rerun train in this process (the same stage,
without paying the imports twice more)."""

import json
import logging
import os
import signal
import subprocess
import sys
import threading
import time

import torch

from conftest import TINY_TRAIN, compose_config
from mts.pipeline.training import ensure_model

EPOCHS = 6


def _overrides(tiny_dataset, cache):
    return ["+experiment=finetune", *TINY_TRAIN, f"train.epochs={EPOCHS}", "train.jitter_px=2",
            "train.lr_decay_epoch=3", "progress=false", f"train.dataset_dir={tiny_dataset}", f"paths.cache_dir={cache}"]


def _finetune(tiny_dataset, cache):
    return [sys.executable, "-m", "mts.experiments", *_overrides(tiny_dataset, cache),
            f"hydra.run.dir={cache}/run_{time.time_ns()}"]


def _train_here(tiny_dataset, cache):
    return ensure_model(compose_config(_overrides(tiny_dataset, cache)))


def _model(cache):
    (model,) = [p for p in (cache / "models").iterdir() if not p.name.startswith(".")]
    return model


def _weights(path):
    return torch.load(path, map_location="cpu", weights_only=True)["state_dict"]


def test_killed_training_resumes_to_the_uninterrupted_result(tiny_dataset, tmp_path, caplog, capfd):
    whole = tmp_path / "whole"
    _train_here(tiny_dataset, whole)

    cut = tmp_path / "cut"
    proc = subprocess.Popen(_finetune(tiny_dataset, cut), cwd=tmp_path, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    metrics = None
    deadline = time.time() + 300
    while proc.poll() is None and time.time() < deadline:
        partial = [p for p in (cut / "models").glob(".*.partial")] if (cut / "models").exists() else []
        if partial and (partial[0] / "checkpoints" / "last.ckpt").exists():
            metrics = partial[0] / "csv" / "metrics.csv"
            break
        time.sleep(0.01)
    time.sleep(0.15)  # into the next epoch's batches
    assert proc.poll() is None, "the training finished before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert metrics is not None and not any(p.name[0] != "." for p in (cut / "models").iterdir())
    with caplog.at_level(logging.INFO, logger="mts"):
        _, hit = _train_here(tiny_dataset, cut)
    assert not hit
    # CPU bf16 training runs in a child process (mimalloc), which logs to the stderr it inherits.
    assert "resuming training" in caplog.text + capfd.readouterr().err

    a, b = _model(whole), _model(cut)
    assert (a / "csv" / "metrics.csv").read_bytes() == (b / "csv" / "metrics.csv").read_bytes()
    # The resumed training's clock counts the epochs before the kill: every epoch, every image.
    clocks = [json.loads((m / "epoch_times.json").read_text()) for m in (a, b)]
    assert [sorted(map(int, c)) for c in clocks] == [list(range(EPOCHS))] * 2
    assert [clocks[0][n]["images"] for n in clocks[0]] == [clocks[1][n]["images"] for n in clocks[0]]
    assert json.loads((b / "metrics.json").read_text())["wall_s"] >= sum(e["wall_s"] for e in clocks[1].values())
    for name in ("last", "best"):
        wa, wb = _weights(a / "checkpoints" / f"{name}.ckpt"), _weights(b / "checkpoints" / f"{name}.ckpt")
        assert wa.keys() == wb.keys() and all(torch.equal(wa[k], wb[k]) for k in wa), name


def test_ctrl_c_during_a_training_in_the_command_lines_process_is_one_line_and_130(tiny_dataset, tmp_path):
    """Lightning's fit turns a KeyboardInterrupt into a silent exit(1): the command line's own
    Ctrl-C handler raises an exception that no library takes for a KeyboardInterrupt, so the
    training stage ends in the one line and status 130, wherever the training runs (here in fp32,
    in a child under bf16). (That the handler puts back the one before it is checked in
    tests/test_stops.py: the in-process harness puts it back as well.)"""
    from command_line import run_command_line

    cache = tmp_path / "cache"

    def ctrl_c_once_training_runs():
        deadline = time.time() + 300
        while time.time() < deadline:
            if any(cache.glob("models/.*.partial/checkpoints/last.ckpt")):
                os.kill(os.getpid(), signal.SIGINT)
                return
            time.sleep(0.01)

    before = signal.signal(signal.SIGINT, signal.default_int_handler)  # as in a terminal
    try:
        sender = threading.Thread(target=ctrl_c_once_training_runs, daemon=True)
        sender.start()
        done = run_command_line(tmp_path, [*_overrides(tiny_dataset, cache), f"hydra.run.dir={tmp_path}/run"])
        sender.join(timeout=10)
        assert not sender.is_alive(), "the training finished before Ctrl-C could be sent"
        assert done.returncode == 130, done.stderr
        assert [line for line in done.stderr.splitlines() if line.startswith("mts:")] == [
            "mts: interrupted; finished work is kept, rerun the same command to resume"]
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
        assert not any(p.name[0] != "." for p in (cache / "models").iterdir())  # nothing published
    finally:
        signal.signal(signal.SIGINT, before)
