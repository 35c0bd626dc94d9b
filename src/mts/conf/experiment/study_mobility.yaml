# @package _global_
# Study: eq. 1's mobility term on the Franka Panda. Series 2 (24 scenes) with the arm for
# w2 = 0, 0.1, 0.25 and 0.5 (w1 = 1 - w2), 3DMTS and Deep-3DMTS (the CNN's gradient of the
# fruit size plus w2 times the arm's mobility gradient). sweep.csv/.md and sweep.png/.pdf give
# each job's means; `python -m mts.analysis.mobility_study <sweep folder>` pairs each trial with
# its w2 = 0 run (the minimum manipulability along the path, the final size, the arm's stops).
# Every job evaluates the same cached model: the training data is servoed at w2 = 0 whatever
# the evaluation weighs.
defaults:
  - table3_series2
  - override /robot: panda
  - override /hydra/sweeper: basic
  - _self_

progress: false
trials:
  n_trials: 24
controller:
  w1: ${mts.complement:${controller.w2}}
evaluation:
  methods: [3dmts, deep_3dmts]

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      controller.w2: 0.0,0.1,0.25,0.5
  callbacks:
    sweep:
      metrics: [3dmts.min_manipulability_mean, deep_3dmts.min_manipulability_mean, 3dmts.final_size_pct_mean,
                deep_3dmts.final_size_pct_mean, 3dmts.final_occlusion_le_5pct, deep_3dmts.final_occlusion_le_5pct]
      x: controller.w2
      title: "Study: eq. 1's mobility weight w2 on the Panda (Series 2, 24 scenes per job)"
