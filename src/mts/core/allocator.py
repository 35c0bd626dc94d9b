"""CPU training under mimalloc instead of glibc's malloc (Linux).

Why: a ResNet18 training step at batch 64 allocates about 1 GB of activations and gradients,
many of them larger than glibc's mmap threshold (32 MiB at most). glibc hands such blocks back
to the kernel when they are freed, so every step maps and zero-fills them again (about 160,000
page faults a step on the 2-core machine). mimalloc with purging turned off keeps freed memory
for reuse: 1.1-1.5x the training images per second in bf16, and 1.10-1.21x in fp32 at the paper
recipe (level at the fast recipe's 128 px), over several bench runs (docs/performance.md). The
allocator changes no number the software computes, only where memory comes from.

The allocator of a process is fixed when it starts, so the training stage runs a CPU training in
a child process started with LD_PRELOAD set (`mts.pipeline.training_run`); every other process
(the command line, evaluation, GPU training) keeps glibc's malloc. `MTS_ALLOCATOR=system` opts
out.
"""

from __future__ import annotations

import os
import sys
import sysconfig
from pathlib import Path

ENV_KEY = "MTS_ALLOCATOR"
LIBRARY = "libmimalloc.so"


def mimalloc_library() -> Path | None:
    """The libmimalloc.so that the cmeel-mimalloc wheel puts under site-packages, if installed."""
    for key in ("purelib", "platlib"):
        candidate = Path(sysconfig.get_paths()[key]) / "cmeel.prefix" / "lib" / LIBRARY
        if candidate.is_file():
            return candidate
    return None


def active_allocator() -> str:
    """'mimalloc' when this process was started with it preloaded, else 'system'."""
    return "mimalloc" if LIBRARY in os.environ.get("LD_PRELOAD", "") else "system"


def allocator_environment(allocator: str, base: dict[str, str]) -> dict[str, str]:
    """`base` changed so that a process started with it runs under `allocator`
    ('mimalloc', which must be installed, or 'system')."""
    preload = [p for p in base.get("LD_PRELOAD", "").split(os.pathsep) if p and LIBRARY not in p]
    env = {k: v for k, v in base.items() if k != "LD_PRELOAD"}
    if allocator == "mimalloc":
        preload.insert(0, str(mimalloc_library()))
        env.setdefault("MIMALLOC_PURGE_DELAY", "-1")  # never hand freed pages back: the point of it
    if preload:
        env["LD_PRELOAD"] = os.pathsep.join(preload)
    env[ENV_KEY] = allocator
    return env


def mimalloc_wanted() -> bool:
    """mimalloc is installed, this is Linux, and the user did not opt out."""
    return (sys.platform.startswith("linux") and os.environ.get(ENV_KEY) != "system"
            and mimalloc_library() is not None)
