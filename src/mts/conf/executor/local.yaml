# This machine's worker processes (mts.core.pools): dataset.workers / evaluation.workers of
# them, 0 = one per CPU this job may use.
_target_: mts.pipeline.executors.LocalProcesses
