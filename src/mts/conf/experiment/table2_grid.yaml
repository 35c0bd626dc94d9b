# @package _global_
# A grid variant of the Table 2 search on Hydra's basic sweeper (around the selected values).
defaults:
  - override /hydra/sweeper: basic
  - override /runner: finetune

progress: false

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      train.lr: 1e-6,1e-5,1e-4
      train.batch_size: 40,64,128
      train.jitter_px: 0,5
  callbacks:
    table2:
      _target_: mts.cli.callbacks.Table2Writer
