"""How a sweep splits into jobs (as Hydra's basic sweeper splits its overrides) and how many of
them share this machine at once: for the command line's one-line check, the check of every job
before the sweep starts, and each job's share of the CPUs."""

from __future__ import annotations

import itertools
import math
import os

from omegaconf import DictConfig

SWEEP_JOBS = "MTS_SWEEP_JOBS"  # jobs in this sweep, for the jobs' share of the CPUs


MAX_JOBS_CHECKED_TOGETHER = 256  # a larger grid is checked a swept value at a time


def sweep_lines(params, overrides: list[str]) -> list[str]:
    """A sweep's overrides in the order Hydra's basic sweeper takes them: the sweeper's `params`
    first, then the command line's, so a key given in both takes the command line's values."""
    return [*(f"{k}={v}" for k, v in (params or {}).items()), *overrides]


def _split(overrides: list[str], config_loader=None):
    """Each override as Hydra's basic sweeper splits it: (override, its jobs' values as
    `key=value` lines), the values None for a sweep the sweeper draws from (an interval) or one
    it cannot list yet (a glob without a config loader)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    for override in OverridesParser.create(config_loader=config_loader).parse_overrides(overrides):
        key = override.get_key_element()
        if not override.is_sweep_override():
            yield override, [override.input_line]
        elif not override.is_discrete_sweep():  # interval(...)
            yield override, None
        else:
            try:
                yield override, [f"{key}={v}" for v in override.sweep_string_iterator()]
            except HydraException:
                if config_loader is not None:
                    raise
                yield override, None  # glob(...) before Hydra has a config loader


def first_of_each_sweep(overrides: list[str]) -> list[str]:
    """A sweep's overrides with each swept key at its first value (interval sweeps left out), to
    compose one representative job."""
    return [values[0] for _, values in _split(overrides) if values]  # an empty range(...) too


def sweep_values(overrides: list[str], config_loader=None, for_checking: bool = False) -> dict[str, list[str]]:
    """Each key of a sweep's overrides with its jobs' values, as `key=value` lines (every
    override in every job; the last value list of a key wins): a plain override is one line as
    given, a choice, range or glob its values (a glob needs the config loader). An interval,
    which its sweeper draws from, is its two ends `for_checking`, else one line as given; so is
    a glob without a loader."""
    values = {}
    for override, listed in _split(overrides, config_loader):
        key = override.get_key_element()
        if listed is not None:
            values[key] = listed
        elif for_checking and not override.is_discrete_sweep():
            interval = override.value()
            values[key] = [f"{key}={interval.start}", f"{key}={interval.end}"]
        else:
            values[key] = [override.input_line]
    return values


def sweep_jobs(config: DictConfig, config_loader=None) -> list[list[str]]:
    """The overrides of the jobs to check before a sweep starts, each job with every override as
    the sweeper gives it (`sweep_values`, intervals at their two ends): every combination, or each
    swept value alone with the others at their first where the combinations are more than
    MAX_JOBS_CHECKED_TOGETHER; none for a sweep without a swept key (its one job is the master
    config, checked already)."""
    lines = sweep_lines(config.hydra.sweeper.get("params"), list(config.hydra.overrides.task))
    lists = list(sweep_values(lines, config_loader, for_checking=True).values())
    if all(len(values) == 1 for values in lists):
        return []
    if math.prod(map(len, lists)) <= MAX_JOBS_CHECKED_TOGETHER:
        return [list(job) for job in itertools.product(*lists)]
    firsts = [values[0] for values in lists]
    alone = dict.fromkeys(tuple([*firsts[:i], value, *firsts[i + 1:]]) for i, values in enumerate(lists)
                          for value in values)
    return [list(job) for job in alone]


def grid_size(overrides: list[str]) -> int:
    """Jobs of a grid sweep over these overrides; interval sweeps count as one (their sweeper
    draws the values)."""
    return max(1, math.prod(len(v) for v in sweep_values(overrides).values()))


def parallel_jobs(launcher: DictConfig) -> int:
    """How many jobs of this sweep share the machine at once: joblib's n_jobs (-1 = one per
    CPU) and submitit-local's array_parallelism, neither more than the sweep has jobs (the
    start-of-sweep check counts them into MTS_SWEEP_JOBS before the first job); on Ray, as
    many as the node has room for at cpus_per_job each. Other launchers start jobs with CPUs
    of their own (SLURM sets each job's affinity)."""
    from mts.core.cpus import available_cpus, machine_cpus

    target = str(launcher.get("_target_", ""))
    jobs = int(os.environ.get(SWEEP_JOBS, 0)) or math.inf
    if "joblib" in target:
        n_jobs = int(launcher.get("n_jobs", 1) or 1)
        return int(min(available_cpus() if n_jobs < 0 else n_jobs, jobs))
    if target.endswith("LocalLauncher"):  # submitit's local launcher: the whole array at once
        return int(min(int(launcher.get("array_parallelism", 256)), jobs, available_cpus()))
    if target.endswith("RayLauncher"):  # a Ray task of cpus_per_job CPUs on a node shared with others
        return max(1, machine_cpus() // int(launcher.get("cpus_per_job", 1)))
    return 1
