"""A local Ray cluster for one block of work (`executor=ray` or `hydra/launcher=ray` with no
address): `ray start --head --block` in a session of its own, which the command line connects to
and stops when the block ends.

Why not `ray.init()`'s own local start: that puts the cluster's processes (GCS, raylet, workers)
in the command line's process group, so a SIGTERM to the whole group, as SLURM sends it to every
process of a job step, stopped them first and the run ended with Ray's status 1 instead of 143.
In a session of its own the cluster hears only the command line, which stops it on its way out
(Ctrl-C, SIGTERM, an error or the end of the block) and, should the command line be killed
outright, through the parent-death signal the head is started with.

Ray 2.61 authenticates every connection with a token (RAY_AUTH_MODE=token by default). A
throwaway cluster gets a fresh random one, given to the head in its environment and to this
process for the block only, so nothing is written to ~/.ray and a user's own token is untouched.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Iterator

from mts.core.errors import UserError

STARTED = "Ray runtime started"  # what `ray start` prints once its processes are up
_PR_SET_PDEATHSIG = 1


@contextlib.contextmanager
def local_head(num_cpus: int, timeout_s: float = 120.0) -> Iterator[tuple[str, Path]]:
    """(the head's address, its temp folder) while a local cluster of `num_cpus` CPUs runs; this
    process holds the cluster's token for the block."""
    folder = Path(tempfile.mkdtemp(prefix="mts-ray-"))
    log_path = folder / "head.log"
    port = _free_port()
    token = secrets.token_hex(32)
    env = {**os.environ, "RAY_AUTH_TOKEN": token, "RAY_USAGE_STATS_ENABLED": "0",
           "RAY_GRACEFUL_SHUTDOWN_DRAIN_TIMEOUT_S": "0"}  # no tasks of a service to drain: stop at once
    command = [sys.executable, "-m", "ray.scripts.scripts", "start", "--head", "--block", f"--port={port}",
               "--node-ip-address=127.0.0.1", f"--num-cpus={num_cpus}", "--include-dashboard=false",
               "--disable-usage-stats", f"--temp-dir={folder}"]
    head = None
    try:
        with open(log_path, "wb") as log_file:
            head = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=log_file, stderr=subprocess.STDOUT,
                                    env=env, start_new_session=True, preexec_fn=_stop_with_parent)
        _wait_started(head, log_path, timeout_s)
        with _holding(token):
            yield f"127.0.0.1:{port}", folder
    finally:
        if head is not None:
            _stop(head)
        shutil.rmtree(folder, ignore_errors=True)


@contextlib.contextmanager
def _holding(token: str) -> Iterator[None]:
    """RAY_AUTH_TOKEN = `token` in this process for the block. Ray's loader caches the token it
    read first, so its cache is cleared on the way in and on the way out."""
    from ray._raylet import AuthenticationTokenLoader

    before = os.environ.get("RAY_AUTH_TOKEN")
    os.environ["RAY_AUTH_TOKEN"] = token
    AuthenticationTokenLoader.instance().reset_cache()
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("RAY_AUTH_TOKEN", None)
        else:
            os.environ["RAY_AUTH_TOKEN"] = before
        AuthenticationTokenLoader.instance().reset_cache()


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _stop_with_parent() -> None:
    """In the head, before it runs: SIGTERM when the command line that started it dies."""
    ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def _wait_started(head: subprocess.Popen, log_path: Path, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while STARTED not in log_path.read_text(errors="replace"):
        if head.poll() is not None or time.monotonic() > deadline:
            lines = [line for line in log_path.read_text(errors="replace").splitlines() if line.strip()]
            reason = lines[-1].strip() if lines else f"exit status {head.poll()}"
            raise UserError(f"executor=ray: the local Ray cluster did not start ({reason})")
        time.sleep(0.1)


def _stop(head: subprocess.Popen, timeout_s: float = 30.0) -> None:
    """SIGTERM to the head's session (the head, GCS, raylet, reaper and workers), SIGKILL to what is
    left of it after `timeout_s`; returns once none of it runs."""
    _signal_group(head.pid, signal.SIGTERM)
    deadline = time.monotonic() + timeout_s
    with contextlib.suppress(subprocess.TimeoutExpired):
        head.wait(timeout=timeout_s)
    while _group_alive(head.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    _signal_group(head.pid, signal.SIGKILL)
    head.wait()


def _signal_group(pgid: int, signum: int) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pgid, signum)


def _group_alive(pgid: int) -> bool:
    """Whether a process of group `pgid` still runs (zombies, which wait for their new parent to
    reap them, do not count)."""
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if fields[2] == str(pgid) and fields[0] != "Z":
            return True
    return False
