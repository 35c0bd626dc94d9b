# @package _global_
# Paper Table 3, Series 1 and Fig. 4: 12 trials from the Table 1 start, each run with the 3DMTS
# baseline and Deep-3DMTS on the same scene. Generates or reuses the dataset and the model.
defaults:
  - override /runner: series
  - override /dataset: beyond_best_view   # a deviation from the paper: README, docs/overshoot.md
trials:
  n_trials: 12
  seed: 1000             # evaluation scenes; the training data starts at dataset.seed=100000
evaluation:
  series: series1
  start_offset: [0.0, 0.0]
  examples: [0, 1, 2, 3]
