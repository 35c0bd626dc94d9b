# @package _global_
# The 3DMTS baseline on 12 eligible random scenes from the Table 1 start (paper section 4).
# Writes trials.csv, trajectories.csv, timings.csv and baseline_trajectories.png.
defaults:
  - override /runner: baseline
trials:
  n_trials: 12
  seed: 0
