"""The Hydra side of `hydra/launcher=ray`: light, since Hydra imports every plugin at start-up;
the launch itself is mts.cli.ray_launcher's (Ray is imported only there)."""

from __future__ import annotations

from typing import Sequence

from hydra.core.utils import JobReturn
from hydra.plugins.launcher import Launcher
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig


class RayLauncher(Launcher):
    def __init__(self, address: str | None = None, num_cpus: int | None = None, cpus_per_job: int = 1) -> None:
        self.address, self.num_cpus, self.cpus_per_job = address, num_cpus, int(cpus_per_job)
        self.config: DictConfig | None = None
        self.task_function: TaskFunction | None = None
        self.hydra_context: HydraContext | None = None

    @staticmethod
    def check_node(node: DictConfig) -> None:
        """Before Hydra writes the sweep folder (mts.experiments.start.ValidateOnStart): one line for a
        bad value or an address nothing answers on."""
        from omegaconf import OmegaConf

        from mts.core.checks import require
        from mts.pipeline.executors import answering

        require(not OmegaConf.is_missing(node, "address"), "hydra.launcher.address", "???",
                "must be set: host:port of the cluster's head (or auto)")
        for name in ("cpus_per_job", "num_cpus"):
            value = node.get(name)
            require(value is None and name == "num_cpus" or isinstance(value, int) and value >= 1,
                    f"hydra.launcher.{name}", value,
                    "must be an integer >= 1" + (" or null" if name == "num_cpus" else ""))
        if node.address not in (None, "auto"):
            answering(str(node.address), "hydra.launcher.address")

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig) -> None:
        self.config, self.task_function, self.hydra_context = config, task_function, hydra_context

    def launch(self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int) -> Sequence[JobReturn]:
        from mts.cli.ray_launcher import launch_on_ray

        return launch_on_ray(self, job_overrides, initial_job_idx)
