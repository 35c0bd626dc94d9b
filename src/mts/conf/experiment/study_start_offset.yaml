# @package _global_
# Study: where Deep-3DMTS stops generalising. Both methods on 24 eligible scenes whose starts are
# offset uniformly by up to ±h on each coordinate, h = 0 ... 15 cm (the training data keeps the
# Table 1 start; Series 2 is h = 5 cm). Success, final size, steps and the paired final-position
# Δ between the methods, with 95 % bootstrap intervals, in sweep.csv/.md and sweep.png/.pdf.
# Every job evaluates the same cached Table 3 model (trained once by the first job).
defaults:
  - table3_series2
  - override /hydra/sweeper: basic
  - _self_

progress: false
trials:
  n_trials: 24
evaluation:
  start_offset: [-0.05, 0.05]

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      evaluation.start_offset: "[0,0],[-0.025,0.025],[-0.05,0.05],[-0.075,0.075],[-0.1,0.1],[-0.15,0.15]"
  callbacks:
    sweep:
      metrics: [3dmts.success, deep_3dmts.success, 3dmts.final_size_pct, deep_3dmts.final_size_pct,
                deep_3dmts.steps, paired.final_position_delta_mm]
      x: evaluation.start_offset
      title: "Study: start offset (24 scenes per job)"
