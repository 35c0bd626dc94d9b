# The randomised training data (conf/dataset/randomized.yaml: Table 1 and the greenhouse, half
# each, the tracked target rule) plus the views past each trajectory's best view that
# conf/dataset/beyond_best_view.yaml adds to the paper's data: without them a CNN trained on
# these scenes never sees the gradient point back and can run past the best view
# (docs/overshoot.md, docs/scenes.md "Greenhouse blocks").
defaults:
  - randomized
  - _self_
beyond_best_view: [0.005, 0.01, 0.015, 0.02, 0.03]
