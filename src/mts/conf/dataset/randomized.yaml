# Training data drawn from the greenhouse distribution (conf/scene/greenhouse.yaml, every range as
# it is there), servoed by 3DMTS with the tracked target rule; trajectories that end on another
# fruit are skipped. The run's scene (Table 1) and the evaluation keep theirs, so
# `+experiment=ood_series recipe=fast dataset=randomized` compares this model with the paper's
# on the same trials. n_trajectories: from the training-set study at the fast recipe (docs/scenes.md).
defaults:
  - paper
  - /scene@scene: table1_and_greenhouse
  - /segmentation@segmentation: hsv_red_tracked
  - _self_
n_trajectories: 110
