# @package _global_
# Study: the four methods over the start-offset study's offsets (0 to ±15 cm on each start
# coordinate, 24 eligible scenes a job): 3DMTS, Deep-3DMTS, Deep-3DMTS without segmentation and
# the hybrid, each compared method's paired final-position Δ to 3DMTS with 95 % bootstrap
# intervals, in one sweep.csv/.md and sweep.png/.pdf. The networks train once (first job).
defaults:
  - study_start_offset
  - _self_

evaluation:
  methods: [3dmts, deep_3dmts, deep_3dmts_full, hybrid]

hydra:
  callbacks:
    sweep:
      metrics: [deep_3dmts.paired.final_position_delta_mm, deep_3dmts_full.paired.final_position_delta_mm,
                hybrid.paired.final_position_delta_mm, deep_3dmts.success, deep_3dmts_full.success, hybrid.success]
      x: evaluation.start_offset
      title: "Study: methods against start offset (24 scenes per job)"
