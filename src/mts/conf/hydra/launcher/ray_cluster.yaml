# A running Ray cluster, by address. Make its token once (`ray get-auth-token --generate`, in
# ~/.ray/auth_token; copy it to every node, or give it as RAY_AUTH_TOKEN), then start it with
# `ray start --head --port=6379` on the head node and `ray start --address=HEAD_HOST:6379` on the
# others; every node needs this package installed (pip install -e '.[ray]') and the cache folder
# mounted at the same path.
#   python -m mts.experiments -m +experiment=study_start_offset hydra/launcher=ray_cluster \
#     hydra.launcher.address=HEAD_HOST:6379 paths.cache_dir=/shared/mts-cache executor=ray \
#     executor.address=HEAD_HOST:6379
defaults:
  - ray
address: ???      # HEAD_HOST:6379
cpus_per_job: 2
