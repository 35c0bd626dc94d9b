# Training data drawn from Table 1 and the greenhouse, half each (conf/scene/table1_and_greenhouse.yaml:
# every greenhouse range as conf/scene/greenhouse.yaml has it), servoed by 3DMTS with the tracked
# target rule; trajectories that end on another fruit are skipped. The run's scene (Table 1) and the
# evaluation keep theirs, so `+experiment=ood_series recipe=fast dataset=randomized` compares this
# model with the Table 3 one on the same trials (`randomized_beyond_best_view`: like for like).
# Table 1 is in the mix because a model trained on the greenhouse alone never sees the white world
# and failed the Table 1 variants (docs/scenes.md, "Training on randomised scenes").
# n_trajectories: the training-set study at the fast recipe there.
defaults:
  - paper
  - /scene@scene: table1_and_greenhouse
  - /segmentation@segmentation: hsv_red_tracked
  - _self_
n_trajectories: 55
