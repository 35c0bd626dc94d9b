"""`hydra/launcher=ray`: a multirun's jobs as Ray tasks, on a local cluster started for the sweep
(the default) or on a running one (`hydra.launcher.address=HOST:PORT`).

Each job is a task of `cpus_per_job` CPUs (its share of a node, as a joblib job's is its share of
this machine), runs in a fresh worker process (`max_calls=1`: no job sees what another left in
its interpreter) and ends as a joblib job does: `result.json`, a NaN objective for a failed job,
and the sweep's callbacks (sweep.csv) after the last. A job carries what Hydra gives every
launcher, the sweep's config and the job's overrides, from which it composes its own record.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path
from typing import Any, Sequence

from hydra.core.hydra_config import HydraConfig
from hydra.core.singleton import Singleton
from hydra.core.utils import JobReturn, configure_log, filter_overrides, run_job, setup_globals
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig, open_dict

from mts.core.errors import UserError
from mts.pipeline.executors import connected_ray, stops_raised

log = logging.getLogger(__name__)


def _execute_job(idx: int, overrides: Sequence[str], hydra_context: HydraContext, config: DictConfig,
                 task_function: TaskFunction, singleton_state: dict[Any, Any], cwd: str) -> JobReturn:
    """One job in its Ray worker, as Hydra's joblib launcher runs one in its process."""
    if os.path.isdir(cwd):  # relative sweep and cache folders mean the command line's folder;
        os.chdir(cwd)       # on a node without it they must be absolute paths on a shared filesystem
    setup_globals()
    Singleton.set_state(singleton_state)
    sweep_config = hydra_context.config_loader.load_sweep_config(config, list(overrides))
    with open_dict(sweep_config):
        sweep_config.hydra.job.id = f"{sweep_config.hydra.job.name}_{idx}"
        sweep_config.hydra.job.num = idx
    HydraConfig.instance().set_config(sweep_config)
    return run_job(hydra_context=hydra_context, config=sweep_config, task_function=task_function,
                   job_dir_key="hydra.sweep.dir", job_subdir_key="hydra.sweep.subdir")


def launch_on_ray(launcher, job_overrides: Sequence[Sequence[str]], initial_job_idx: int) -> Sequence[JobReturn]:
    """Every job of the batch as a Ray task; their returns in job order."""
    from mts.cli.app import exit_with

    setup_globals()
    config, task_function, hydra_context = launcher.config, launcher.task_function, launcher.hydra_context
    assert config is not None and task_function is not None and hydra_context is not None
    configure_log(config.hydra.hydra_logging, config.hydra.verbose)
    try:  # the node's values were checked before the sweep began (RayLauncher.check_node)
        with connected_ray(launcher.address, launcher.num_cpus, "hydra.launcher.address") as ray:
            return _launch(ray, launcher, config, job_overrides, initial_job_idx)
    except UserError as err:
        exit_with(err)


def _launch(ray, launcher, config: DictConfig, job_overrides: Sequence[Sequence[str]],
            initial_job_idx: int) -> Sequence[JobReturn]:
    sweep_dir = Path(str(config.hydra.sweep.dir))
    sweep_dir.mkdir(parents=True, exist_ok=True)
    log.info("Ray (%s) is launching %d jobs of %d CPUs each, sweep output dir: %s",
             launcher.address or "a local cluster", len(job_overrides), launcher.cpus_per_job, sweep_dir)
    for idx, overrides in enumerate(job_overrides):
        log.info("\t#%d : %s", idx, " ".join(filter_overrides(overrides)))
    job = ray.remote(num_cpus=launcher.cpus_per_job, max_calls=1)(_execute_job)
    state = Singleton.get_state()
    refs = [job.remote(initial_job_idx + idx, overrides, launcher.hydra_context, config, launcher.task_function,
                       state, os.getcwd())
            for idx, overrides in enumerate(job_overrides)]
    with stops_raised():
        return ray.get(refs)
