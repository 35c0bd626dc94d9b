# @package _global_
# The Table 2 search in miniature (tiny dataset, 1-2 epochs, 3 trials) for a quick check.
defaults:
  - table2_search
  - _self_

camera:
  image_size: 128
dataset:
  n_trajectories: 3
  samples_per_trajectory: 6
  n_early: 2
  n_middle: 1
  n_last: 2
model:
  input_size: 64
train:
  lr_decay_epoch: 1   # an epoch of every swept training (1-2 epochs)

hydra:
  sweeper:
    n_trials: 3
    params:
      train.epochs: int(interval(1, 2))
      train.batch_size: int(interval(4, 8))
      train.lr: tag(log, interval(1e-6, 1e-4))
      train.jitter_px: int(interval(0, 3))
