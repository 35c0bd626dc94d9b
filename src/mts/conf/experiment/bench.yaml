# @package _global_
# Speed of everything, side by side in one run: per-step servo stage times and rates of every
# method of bench.methods, the render limit and data generation's throughput against it (serial, 2 workers),
# Lightning against a bare training loop, and table3_series2's stage times. Uses (and if
# needed builds) the pipeline's cached model. Writes bench.csv and bench.md.
defaults:
  - override /runner: bench
  - override /dataset: beyond_best_view   # table3_series2's data, whose pipeline it times
trials:
  seed: 2000
evaluation:             # the servo timings and the pipeline run use Series 2's settings
  series: series2
  start_offset: [-0.05, 0.05]
  examples: []
