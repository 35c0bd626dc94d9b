# The benchmark: pipeline stages, servo rates, render limit, data generation and training speed.
_target_: mts.experiments.bench.BenchRunner
