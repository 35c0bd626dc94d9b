# @package _global_
# Study: the CNN's input size. For model.input_size 128, 160, 192 and 224 (the paper's), the
# whole Series 2 pipeline on 24 trials: training time and images per second, validation MSE and
# median cosine, the Deep-3DMTS servo rate and Table 3's figures with 95 % bootstrap intervals,
# in sweep.csv/.md and sweep.png/.pdf. Each input size trains its own model (cached by key).
defaults:
  - table3_series2
  - override /hydra/sweeper: basic
  - _self_

progress: false
trials:
  n_trials: 24

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      model.input_size: 128,160,192,224
  callbacks:
    sweep:
      metrics: [model.wall_s, model.train_images_per_s, model.final.val/mse, model.final.val/median_cos,
                deep_3dmts.step_ms_median, deep_3dmts.success, paired.final_position_delta_mm,
                paired.final_size_delta_pp]
      x: model.input_size
      title: "Study: CNN input size (Series 2, 24 scenes per job)"
