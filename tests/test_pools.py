"""The worker pool: an interrupted block stops its workers at once and leaves none behind."""

import multiprocessing
import time

import pytest

from mts.core.pools import spawn_pool


def test_an_interrupted_pool_leaves_no_worker_alive_and_does_not_wait_for_its_jobs():
    before = set(multiprocessing.active_children())
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        with spawn_pool(2) as pool:
            futures = [pool.submit(time.sleep, 30) for _ in range(4)]
            while not any(f.running() for f in futures):
                time.sleep(0.05)
            raise KeyboardInterrupt
    assert time.perf_counter() - t0 < 20  # the 30 s jobs were not waited for
    assert set(multiprocessing.active_children()) <= before
    assert all(f.cancelled() or f.done() for f in futures)


def test_a_finished_pool_returns_every_result():
    with spawn_pool(2) as pool:
        assert sorted(pool.map(abs, [-3, -1, 2])) == [1, 2, 3]
