# @package _global_
# The benchmark in miniature, on the smoke pipeline's tiny data and model (numbers mean little).
defaults:
  - smoke
  - bench
  - _self_
bench:
  trials: 1
  render_repeats: 10
  datagen_trajectories: 2
  train_batches: 2
  recipes: [paper, fast]  # the smoke experiment's own sizes and epochs win over both recipes here
