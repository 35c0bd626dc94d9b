# @package _global_
# The out-of-distribution series: every method of evaluation.methods on 24 eligible scenes of
# each variant (conf/ood/), Series 2's protocol otherwise. The models are trained on the run's
# scene (Table 1, table3_series2's data: `beyond_best_view`); each variant changes only the
# evaluation's scene, segmentation or starts. sweep.csv/.md and sweep.png/.pdf: per variant and
# method, success (final occlusion <= 5 %, not ended on another fruit) with its 95 % bootstrap
# interval, the paired final-position Δ, the final size, overshoots and wrong-fruit endings.
defaults:
  - table3_series2
  - /ood: table1_offset10   # after the series, so a variant's values win over its
  - override /hydra/sweeper: basic
  - _self_

progress: false
trials:
  n_trials: 24
  seed: 6000
evaluation:
  methods: [3dmts, deep_3dmts, deep_3dmts_full, hybrid]
  videos: []

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      ood: table1_offset10,two_leaves,big_leaf,shifted_light,neighbour,greenhouse
  callbacks:
    sweep:
      metrics: [3dmts.success, deep_3dmts.success, deep_3dmts_full.success, hybrid.success,
                deep_3dmts.paired.final_position_delta_mm, hybrid.paired.final_position_delta_mm,
                3dmts.final_size_pct, deep_3dmts.final_size_pct, deep_3dmts.overshoot, hybrid.overshoot,
                3dmts.wrong_fruit, deep_3dmts.wrong_fruit, hybrid.wrong_fruit]
      x: ood
      title: "Out-of-distribution series (24 scenes per variant)"
