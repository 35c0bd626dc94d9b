# @package _global_
# The soak: 1000 fresh scenes, each run by 3DMTS and by Deep-3DMTS, in one process, with its
# resident memory, file descriptors, pybullet clients and step times recorded (soak.csv, soak.md,
# soak.png/.pdf). It looks for leaks, not for accuracy, so it uses the smoke pipeline's tiny
# model and 128 px cameras; `evaluation.checkpoint=PATH` soaks a real model instead.
defaults:
  - smoke
  - override /runner: soak
  - _self_
progress: true
trials:
  seed: 20000          # far from the training data's seeds
  max_candidates: 5000
