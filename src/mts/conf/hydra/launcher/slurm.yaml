# A SLURM cluster through submitit: each job of a multirun a SLURM job, with the cache on a
# filesystem every node mounts (paths.cache_dir). submitit requeues a job that gets SIGUSR2
# (signal_delay_s before its time limit, and on preemption where the cluster signals it) up to
# max_num_timeout times; the requeued job reruns its overrides and resumes from the cache, so it
# ends with the bytes of an uninterrupted one.
#   python -m mts.experiments -m +experiment=study_start_offset hydra/launcher=slurm \
#     hydra.launcher.partition=cpu paths.cache_dir=/shared/mts-cache
defaults:
  - submitit_slurm
partition: null       # your cluster's partition
cpus_per_task: 8
tasks_per_node: 1
mem_gb: 16
timeout_min: 240
max_num_timeout: 3
signal_delay_s: 120
additional_parameters: {}
