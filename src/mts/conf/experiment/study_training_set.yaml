# @package _global_
# Study: how much data Deep-3DMTS needs. At the fast recipe, the model trained on 10, 20, 40, 55
# (the paper) and 110 3DMTS trajectories of 30 samples and 5 views past the best view each (the
# Table 3 data; split 70:30 as always), then Series 2 on 24 scenes: validation MSE and median
# cosine, Deep-3DMTS success and the paired final-position Δ to the baseline, with 95 % bootstrap
# intervals, in sweep.csv/.md and sweep.png/.pdf. The datasets are the first eligible seeds in
# seed order, so each smaller one holds the first trajectories of the larger ones (its validation
# set differs with it).
defaults:
  - table3_series2
  - override /recipe: fast
  - override /hydra/sweeper: basic
  - _self_

progress: false
trials:
  n_trials: 24

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      dataset.n_trajectories: 10,20,40,55,110
  callbacks:
    sweep:
      metrics: [model.final.val/mse, model.final.val/median_cos, deep_3dmts.success,
                paired.final_position_delta_mm, paired.final_size_delta_pp]
      x: dataset.n_trajectories
      title: "Study: training-set size at the fast recipe (Series 2, 24 scenes per job)"
