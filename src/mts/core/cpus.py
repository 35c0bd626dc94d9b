"""How many CPUs this job may use, and how many worker processes that makes.

The count comes from the CPUs this process may run on (`os.sched_getaffinity`: SLURM and
containers restrict it, `os.cpu_count` does not), divided among the jobs of a parallel sweep
that run side by side on one machine (the command line sets that share once per job).
"""

from __future__ import annotations

import os

_parallel_jobs = 1


def share_with_parallel_jobs(n_jobs: int) -> None:
    """This job runs beside n_jobs - 1 others on the same CPUs (a local parallel sweep)."""
    global _parallel_jobs
    _parallel_jobs = max(1, int(n_jobs))


def parallel_jobs() -> int:
    """The jobs this one shares the CPUs with, itself included (share_with_parallel_jobs)."""
    return _parallel_jobs


def machine_cpus() -> int:
    """The CPUs this process may run on, whatever share of them this job has."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def available_cpus() -> int:
    return max(1, machine_cpus() // _parallel_jobs)


def worker_count(requested: int, jobs: int) -> int:
    """`requested` processes, 0 = one per available CPU; never more than there are jobs."""
    return max(1, min(requested or available_cpus(), jobs))
