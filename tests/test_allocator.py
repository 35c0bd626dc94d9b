"""CPU training runs in a child process under mimalloc (when installed); nothing else does, and
the allocator changes no result."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
import torch
from conftest import TINY_TRAIN

from mts.core.allocator import ENV_KEY, LIBRARY, allocator_environment, mimalloc_library
needs_mimalloc = pytest.mark.skipif(
    not sys.platform.startswith("linux") or mimalloc_library() is None or torch.cuda.is_available(),
    reason="mimalloc is used for CPU training on Linux only")


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", ENV_KEY, "MIMALLOC_PURGE_DELAY")}
    return {**env, **extra}


@needs_mimalloc
def test_allocator_environment_swaps_only_mimalloc_in_the_preload_list():
    library = str(mimalloc_library())
    base = {"LD_PRELOAD": f"/opt/libother.so:{library}", "PATH": "/bin"}
    system = allocator_environment("system", base)
    assert system["LD_PRELOAD"] == "/opt/libother.so" and system[ENV_KEY] == "system" and system["PATH"] == "/bin"
    mimalloc = allocator_environment("mimalloc", system)
    assert mimalloc["LD_PRELOAD"] == f"{library}:/opt/libother.so" and mimalloc["MIMALLOC_PURGE_DELAY"] == "-1"
    assert "LD_PRELOAD" not in allocator_environment("system", {"LD_PRELOAD": library})


@needs_mimalloc
def test_only_the_training_process_runs_under_mimalloc_and_training_is_identical(tiny_dataset, tmp_path):
    metrics, keys = {}, {}
    for allocator in ("mimalloc", "system"):
        env = _env(**({ENV_KEY: "system"} if allocator == "system" else {}))
        probe = ("import os, runpy, sys; sys.argv = sys.argv[1:]; "
                 "print('PARENT', os.environ.get('LD_PRELOAD', ''), file=sys.stderr); "
                 "runpy.run_module('mts.experiments', run_name='__main__')")
        done = subprocess.run([sys.executable, "-c", probe, "mts", "+experiment=finetune", *TINY_TRAIN,
                               "train.epochs=2", "progress=false", f"train.dataset_dir={tiny_dataset}",
                               f"paths.cache_dir={tmp_path / allocator}"],
                              cwd=tmp_path, env=env, capture_output=True, text=True, check=True)
        assert LIBRARY not in done.stderr.split("PARENT", 1)[1].splitlines()[0]  # the command line: glibc
        (model,) = [p.parent for p in (tmp_path / allocator / "models").glob("*/metrics.json")]
        assert json.loads((model / "metrics.json").read_text())["allocator"] == allocator  # the trainer
        metrics[allocator], keys[allocator] = (model / "csv" / "metrics.csv").read_text(), model.name
    assert metrics["mimalloc"] == metrics["system"] and keys["mimalloc"] == keys["system"]  # one model, one key
