"""How a sweep splits into jobs (as Hydra's basic sweeper splits its overrides) and how many of
them share this machine at once: for the command line's one-line check, the check of every job
before the sweep starts, and each job's share of the CPUs."""

from __future__ import annotations

import math
import os

from omegaconf import DictConfig

SWEEP_JOBS = "MTS_SWEEP_JOBS"  # jobs in this sweep, for the jobs' share of the CPUs


def first_of_each_sweep(overrides: list[str]) -> list[str]:
    """A sweep's overrides with each swept key at its first value (interval sweeps left out), to
    compose one representative job."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    single = []
    for override in OverridesParser.create().parse_overrides(overrides):
        if not override.is_sweep_override():
            single.append(override.input_line)
            continue
        try:
            first = next(iter(override.sweep_string_iterator()))
        except (StopIteration, HydraException):  # interval(...): the sweeper draws it
            continue
        single.append(f"{override.get_key_element()}={first}")
    return single


def sweep_values(overrides: list[str], config_loader=None, for_checking: bool = False) -> dict[str, list[str]]:
    """Each key of a sweep's overrides with its jobs' values, as `key=value` lines, split as
    Hydra's basic sweeper splits them (every override in every job; the last value list of a key
    wins): a plain override is one line as given, a choice, range or glob its values (a glob
    needs the config loader). An interval, which its sweeper draws from, is its two ends
    `for_checking`, else one line; so is a glob without a loader, unless `for_checking`."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    values = {}
    for override in OverridesParser.create(config_loader=config_loader).parse_overrides(overrides):
        key = override.get_key_element()
        if not override.is_sweep_override():
            values[key] = [override.input_line]
        elif not override.is_discrete_sweep():  # interval(...)
            interval = override.value()
            values[key] = ([f"{key}={interval.start}", f"{key}={interval.end}"] if for_checking
                           else [override.input_line])
        else:
            try:
                values[key] = [f"{key}={v}" for v in override.sweep_string_iterator()]
            except HydraException:
                if for_checking:
                    raise
                values[key] = [override.input_line]  # glob(...) before Hydra has a config loader
    return values


def grid_size(overrides: list[str]) -> int:
    """Jobs of a grid sweep over these overrides; interval sweeps count as one (their sweeper
    draws the values)."""
    return max(1, math.prod(len(v) for v in sweep_values(overrides).values()))


def parallel_jobs(launcher: DictConfig) -> int:
    """How many jobs of this sweep share the machine at once: joblib's n_jobs (-1 = one per
    CPU) and submitit-local's array_parallelism, neither more than the sweep has jobs (the
    command line counts them into MTS_SWEEP_JOBS before Hydra starts the sweep); on Ray, as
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
