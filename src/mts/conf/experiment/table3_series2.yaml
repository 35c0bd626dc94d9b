# @package _global_
# Paper Table 3, Series 2 and Figs. 5-6: 12 trials with a uniform [-0.05, 0.05] m offset on
# each start coordinate, baseline and Deep-3DMTS on the same scene and start.
defaults:
  - override /runner: series
  - override /dataset: beyond_best_view   # a deviation from the paper: README, docs/overshoot.md
trials:
  n_trials: 12
  seed: 2000
evaluation:
  series: series2
  start_offset: [-0.05, 0.05]   # evaluation starts only: the training data keeps the Table 1 start
  examples: []
