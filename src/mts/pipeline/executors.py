"""Where independent simulations run (the `executor` group): this machine's worker processes
(`executor=local`, the default) or the tasks of a Ray cluster (`executor=ray`).

Either hands out `concurrent.futures.Future`s, so a caller's loop is the same for both (data
generation takes seeds in order and stores each finished one; the evaluation collects trials in
trial order), and so are the bytes it writes: no result depends on which worker ran it. A Ray
worker that dies has its task run again (`max_retries`), as a killed local run is rerun.
"""

from __future__ import annotations

import contextlib
import signal
import socket
import threading
import uuid
from concurrent.futures import FIRST_COMPLETED, Future, wait
from dataclasses import dataclass
from typing import Any, Callable, Iterator

from mts.core.checks import require
from mts.core.cpus import available_cpus, worker_count
from mts.core.errors import UserError
from mts.core.pools import spawn_pool
from mts.pipeline.ray_head import local_head


class _LocalFutures:
    def wait_any(self, futures: set[Future]) -> tuple[set[Future], set[Future]]:
        """(the finished, the rest), once at least one has finished."""
        return wait(futures, return_when=FIRST_COMPLETED)


class InlinePool(_LocalFutures):
    """One worker: each job runs here, at once, in this process."""

    workers = 1
    inline = True

    def submit(self, fn: Callable, *args: Any) -> Future:
        future: Future = Future()
        future.set_result(fn(*args))
        return future


class ProcessPool(_LocalFutures):
    """Spawned worker processes on this machine (mts.core.pools)."""

    inline = False

    def __init__(self, executor, workers: int) -> None:
        self._executor, self.workers = executor, workers

    def submit(self, fn: Callable, *args: Any) -> Future:
        return self._executor.submit(fn, *args)


@dataclass
class ExecutorBase:
    """What every executor file holds: `_target_` names a dataclass of these fields and its own,
    with `check(key)` and `pool(requested, jobs, initializer, initargs)`, a context that hands
    out futures. Which executor ran never changes a result, so no cache key holds it."""

    _target_: str

    def check(self, key: str) -> None:
        pass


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
        with connected_ray(self.address, self.num_cpus) as ray:
            room = int(ray.cluster_resources().get("CPU", 1)) // self.cpus_per_task
            workers = max(1, min(requested or room, jobs))
            pool = RayPool(ray, workers, self.cpus_per_task, self.max_retries, initializer, initargs)
            try:
                yield pool
            finally:
                pool.cancel_pending()


@contextlib.contextmanager
def connected_ray(address: str | None, num_cpus: int | None, key: str = "executor.address") -> Iterator[Any]:
    """The ray module, connected for the block: to the cluster this process already works for (a
    job of hydra/launcher=ray), to `address` (which stays connected for the run's later stages),
    or, with `address` null, to a local cluster of `num_cpus` CPUs (null = this job's share of the
    machine) started for the block and stopped after it (mts.pipeline.ray_head), never one that
    RAY_ADDRESS or an earlier `ray start` left. A missing package or an address nothing answers
    on is one line, before any work."""
    try:
        import ray
    except ImportError:
        raise UserError("executor=ray and hydra/launcher=ray need Ray: pip install -e '.[ray]'") from None
    if ray.is_initialized():
        yield ray
        return
    if address is not None:
        if address != "auto":
            answering(address, key)
        _connect(ray, address, key, f"{key}={address!r}: no Ray cluster answers there")
        yield ray
        return
    with local_head(num_cpus or available_cpus()) as (head, temp_dir):
        _connect(ray, head, key, "executor=ray: the local Ray cluster did not start",
                 _node_ip_address="127.0.0.1", _temp_dir=str(temp_dir))
        try:
            yield ray
        finally:
            ray.shutdown()


def _connect(ray, address: str, key: str, failure: str, **local: str) -> None:
    """ray.init, with the command line's SIGTERM handler kept (ray.init installs its own)."""
    on_sigterm = signal.getsignal(signal.SIGTERM)
    try:
        ray.init(address=address, include_dashboard=False, logging_level="warning", log_to_driver=True, **local)
    except (ConnectionError, RuntimeError, ValueError) as err:
        raise UserError(f"{failure} ({str(err).splitlines()[0] if str(err) else type(err).__name__})") from None
    finally:
        if on_sigterm is not None and threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGTERM, on_sigterm)


def answering(address: str, key: str, timeout_s: float = 5.0) -> None:
    """Fail in one line (a ConfigError), at once, when `address` is not host:port or nothing
    listens there."""
    host, _, port = address.removeprefix("ray://").rpartition(":")
    require(bool(host) and port.isdigit(), key, address, "must be host:port of a Ray head, auto, or null")
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as err:
        require(False, key, address, f"no Ray cluster answers there ({err.strerror or err})")


@contextlib.contextmanager
def stops_raised() -> Iterator[None]:
    """Ctrl-C or SIGTERM inside a blocking Ray call, as itself: Ray's compiled wait runs the
    signal handler, and its exception comes back wrapped in a SystemError."""
    try:
        yield
    except SystemError as err:
        stop = err.__context__
        if isinstance(stop, BaseException) and not isinstance(stop, Exception):
            raise stop from None
        raise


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
        self._init = initializer, ray.put(initargs)  # sent once, not with every task
        self._refs: dict[Future, Any] = {}

    def submit(self, fn: Callable, *args: Any) -> Future:
        ref = self._remote.remote(self._token, *self._init, fn, args)
        future: Future = Future()
        self._refs[future] = ref
        ref.future().add_done_callback(lambda done: _settle(future, done, self._ray))
        return future

    def wait_any(self, futures: set[Future]) -> tuple[set[Future], set[Future]]:
        """(the finished, the rest), once at least one has finished. Waits in `ray.wait`, so that a
        job that is itself a Ray task (hydra/launcher=ray) lends its CPUs to its own tasks meanwhile."""
        refs = {self._refs[f]: f for f in futures}
        done: set[Future] = set()
        while not done:  # a second at a time: Ctrl-C and SIGTERM are handled between the waits
            with stops_raised():
                ready, _ = self._ray.wait(list(refs), num_returns=1, timeout=1.0)
            done = {refs[r] for r in ready} | {f for f in futures if f.done()}
        for future in done:
            with contextlib.suppress(Exception):  # not a stop (Ctrl-C, SIGTERM) that comes meanwhile
                future.exception()  # the callback settles it a moment after Ray does
        return done, set(futures) - done

    def cancel_pending(self, timeout_s: float = 30.0) -> None:
        """Stop what is still running or queued (after an error, Ctrl-C or SIGTERM, or the extra
        seeds a finished data generation no longer needs), and wait until it has stopped, so that
        none writes into a cache entry after the stage has published it."""
        refs = list(self._refs.values())  # by Ray's state: a future its caller cancelled still has a task running
        _, unfinished = self._ray.wait(refs, num_returns=len(refs), timeout=0) if refs else ([], [])
        for ref in unfinished:
            with contextlib.suppress(Exception):
                self._ray.cancel(ref, force=True)
        if unfinished:
            with contextlib.suppress(Exception):
                self._ray.wait(unfinished, num_returns=len(unfinished), timeout=timeout_s)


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
