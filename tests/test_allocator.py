"""The command line runs under mimalloc (when installed), and that changes no result."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from conftest import TINY_TRAIN

from mts.allocator import ENV_KEY, allocator_environment, mimalloc_library

PROBE = ("from mts.allocator import prefer_mimalloc, active_allocator; prefer_mimalloc(); "
         "print(active_allocator(), 'libmimalloc' in open('/proc/self/maps').read())")
needs_mimalloc = pytest.mark.skipif(not sys.platform.startswith("linux") or mimalloc_library() is None,
                                    reason="mimalloc is installed on Linux only")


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
def test_the_process_restarts_with_mimalloc_loaded_and_can_opt_out():
    run = subprocess.run([sys.executable, "-c", PROBE], env=_env(), capture_output=True, text=True, check=True)
    assert run.stdout.split() == ["mimalloc", "True"]
    run = subprocess.run([sys.executable, "-c", PROBE], env=_env(**{ENV_KEY: "system"}), capture_output=True,
                         text=True, check=True)
    assert run.stdout.split() == ["system", "False"]


@needs_mimalloc
def test_training_is_identical_under_either_allocator(tiny_dataset, tmp_path):
    metrics = {}
    for allocator in ("mimalloc", "system"):
        env = _env(**({ENV_KEY: "system"} if allocator == "system" else {}))
        subprocess.run([sys.executable, "-m", "mts.experiments", "+experiment=finetune", *TINY_TRAIN,
                        "train.epochs=2", "progress=false", f"train.dataset_dir={tiny_dataset}",
                        f"paths.cache_dir={tmp_path / allocator}"],
                       cwd=tmp_path, env=env, capture_output=True, text=True, check=True)
        (model,) = [p.parent for p in (tmp_path / allocator / "models").glob("*/metrics.json")]
        summary = json.loads((model / "metrics.json").read_text())
        assert summary["allocator"] == allocator
        metrics[allocator] = (model / "csv" / "metrics.csv").read_text()
    assert metrics["mimalloc"] == metrics["system"]
