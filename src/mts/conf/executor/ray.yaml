# A Ray cluster's tasks (pip install -e '.[ray]'): each seed of data generation and each trial
# of an evaluation a task of cpus_per_task CPUs, dataset.workers / evaluation.workers of them in
# flight (0 = as many as the cluster has room for). The bytes are those of executor=local.
#   executor=ray                                   a local cluster, started for the stage
#   executor=ray executor.address=HEAD_HOST:6379   a running cluster (`ray start --head` there);
#                                                  every node needs mts installed and the
#                                                  cache folder (paths.cache_dir) mounted alike
_target_: mts.pipeline.executors.RayTasks
address: null      # null: start a local cluster; host:port of a running cluster's head; or auto
num_cpus: null     # the local cluster's CPUs (null: this job's share of the machine)
cpus_per_task: 1
max_retries: 3     # a task whose worker dies (killed, out of memory, a lost node) runs again
