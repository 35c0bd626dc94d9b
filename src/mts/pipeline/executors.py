"""Where independent simulations run (the `executor` group): this machine's worker processes
(`executor=local`, the default) or the tasks of a Ray cluster (`executor=ray`).

Either hands out `concurrent.futures.Future`s, so a caller's loop is the same for both (data
generation takes seeds in order and stores each finished one; the evaluation collects trials in
trial order), and so are the bytes it writes: no result depends on which worker ran it. A Ray
worker that dies has its task run again (`max_retries`), as a killed local run is rerun.
"""

from __future__ import annotations

import contextlib
import socket
import uuid
from concurrent.futures import Future
from dataclasses import dataclass
from typing import Any, Callable, Iterator

from mts.config.checks import require
from mts.config.executor import ExecutorBase
from mts.core.cpus import available_cpus, worker_count
from mts.core.errors import UserError
from mts.core.pools import spawn_pool


class InlinePool:
    """One worker: each job runs here, at once, in this process."""

    workers = 1
    inline = True

    def submit(self, fn: Callable, *args: Any) -> Future:
        future: Future = Future()
        future.set_result(fn(*args))
        return future


class ProcessPool:
    """Spawned worker processes on this machine (mts.core.pools)."""

    inline = False

    def __init__(self, executor, workers: int) -> None:
        self._executor, self.workers = executor, workers

    def submit(self, fn: Callable, *args: Any) -> Future:
        return self._executor.submit(fn, *args)


@dataclass
class LocalProcesses(ExecutorBase):
    """`executor=local`: `requested` worker processes (0 = one per CPU this job may use)."""

    def threads_per_worker(self, requested: int, jobs: int) -> int:
        """Each worker's share of the CPUs this job may use, for its torch work."""
        return max(1, available_cpus() // worker_count(requested, jobs))

    @contextlib.contextmanager
    def pool(self, requested: int, jobs: int, initializer: Callable | None = None,
             initargs: tuple = ()) -> Iterator[InlinePool | ProcessPool]:
        workers = worker_count(requested, jobs)
        if workers == 1:
            yield InlinePool()
            return
        with spawn_pool(workers, initializer, initargs) as executor:
            yield ProcessPool(executor, workers)


@dataclass
class RayTasks(ExecutorBase):
    """`executor=ray`: each job a Ray task of `cpus_per_task` CPUs, `requested` of them in flight
    (0 = as many as the cluster has room for). `address` names a running cluster (`host:port`
    of its head, or `auto`); null starts a local one of `num_cpus` CPUs (null = this job's share
    of the machine) for the pool's lifetime."""

    address: str | None
    num_cpus: int | None
    cpus_per_task: int
    max_retries: int

    def threads_per_worker(self, requested: int, jobs: int) -> None:
        """None: torch's own count, which Ray sets to the task's CPUs (OMP_NUM_THREADS)."""
        return None

    def check(self, key: str) -> None:
        if self.address not in (None, "auto"):  # before any work: Ray itself would retry for a minute
            answering(self.address, f"{key}.address")
        require(self.cpus_per_task >= 1, f"{key}.cpus_per_task", self.cpus_per_task, "must be >= 1")
        require(self.max_retries >= 0, f"{key}.max_retries", self.max_retries, "must be >= 0")
        require(self.num_cpus is None or self.num_cpus >= 1, f"{key}.num_cpus", self.num_cpus, "must be >= 1 or null")

    @contextlib.contextmanager
    def pool(self, requested: int, jobs: int, initializer: Callable | None = None,
             initargs: tuple = ()) -> Iterator["RayPool"]:
        ray, started = connect_ray(self.address, self.num_cpus)
        try:
            room = int(ray.cluster_resources().get("CPU", 1)) // self.cpus_per_task
            workers = max(1, min(requested or room, jobs))
            pool = RayPool(ray, workers, self.cpus_per_task, self.max_retries, initializer, initargs)
            try:
                yield pool
            finally:
                pool.cancel_pending()
        finally:
            if started:
                ray.shutdown()  # the local cluster's processes go with the pool


def connect_ray(address: str | None, num_cpus: int | None, key: str = "executor.address"):
    """(the ray module, whether this call started the cluster). A missing package or an address
    nothing answers on is one line, before any work."""
    try:
        import ray
    except ImportError:
        raise UserError("executor=ray and hydra/launcher=ray need Ray: pip install -e '.[ray]'") from None
    if ray.is_initialized():
        return ray, False
    if address not in (None, "auto"):
        answering(address, key)
    options = dict(include_dashboard=False, logging_level="warning", log_to_driver=True)
    try:
        if address is None:
            ray.init(num_cpus=num_cpus or available_cpus(), **options)
        else:
            ray.init(address=address, **options)
    except (ConnectionError, RuntimeError, ValueError) as err:
        raise UserError(f"{key}={address!r}: no Ray cluster answers there "
                        f"({str(err).splitlines()[0] if str(err) else type(err).__name__})") from None
    return ray, address is None


def answering(address: str, key: str, timeout_s: float = 5.0) -> None:
    """Fail in one line (a ConfigError), at once, when `address` is not host:port or nothing
    listens there."""
    host, _, port = address.removeprefix("ray://").rpartition(":")
    require(bool(host) and port.isdigit(), key, address, "must be host:port of a Ray head, auto, or null")
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as err:
        require(False, key, address, f"no Ray cluster answers there ({err.strerror or err})")


_ready: str | None = None  # the pool whose initializer has run in this Ray worker process


def _ray_job(token: str, initializer: Callable | None, initargs: tuple, fn: Callable, args: tuple) -> Any:
    """One job in a Ray worker: the pool's initializer first, once per worker process (as a
    local pool's worker runs it once), then the job."""
    global _ready
    if initializer is not None and _ready != token:
        initializer(*initargs)
        _ready = token
    return fn(*args)


class RayPool:
    inline = False

    def __init__(self, ray, workers: int, cpus_per_task: int, max_retries: int, initializer: Callable | None,
                 initargs: tuple) -> None:
        self._ray, self.workers = ray, workers
        self._remote = ray.remote(num_cpus=cpus_per_task, max_retries=max_retries, retry_exceptions=False)(_ray_job)
        self._token = uuid.uuid4().hex
        self._init = initializer, initargs
        self._refs: list = []

    def submit(self, fn: Callable, *args: Any) -> Future:
        ref = self._remote.remote(self._token, *self._init, fn, args)
        self._refs.append(ref)
        future: Future = Future()
        ref.future().add_done_callback(lambda done: _settle(future, done, self._ray))
        return future

    def cancel_pending(self) -> None:
        """Stop what is still running or queued (after an error, Ctrl-C or SIGTERM, or the
        extra seeds a finished data generation no longer needs)."""
        for ref in self._refs:
            with contextlib.suppress(Exception):
                self._ray.cancel(ref, force=True)


def _settle(future: Future, done: Future, ray) -> None:
    """The job's result, or its own exception (a UserError stays one line), not Ray's wrapper;
    nothing for a future its caller cancelled (the seeds a finished stage no longer needs)."""
    if not future.set_running_or_notify_cancel():
        return
    try:
        future.set_result(done.result())
    except ray.exceptions.RayTaskError as err:
        future.set_exception(err.cause if isinstance(err.cause, BaseException) else err)
    except BaseException as err:  # noqa: BLE001 - the worker died past its retries, or was cancelled
        future.set_exception(err)
