# hydra/launcher=ray (pip install -e '.[ray]'): each job of a multirun a Ray task of cpus_per_job
# CPUs, on a local cluster started for the sweep (address: null), or on a running cluster:
#   -m ... hydra/launcher=ray hydra.launcher.address=HEAD_HOST:6379   (or hydra/launcher=ray_cluster)
_target_: hydra_plugins.mts_ray_launcher.ray_launcher.RayLauncher
address: null     # null: a local cluster of num_cpus CPUs; host:port of a running head; or auto
num_cpus: null    # the local cluster's CPUs (null: this machine's)
cpus_per_job: 1
