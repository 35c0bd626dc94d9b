# The paper's training data (conf/dataset/paper.yaml) plus five views past each trajectory's
# best view: the camera moved 0.5-3 cm along its optical axis from 3DMTS's end pose, where the
# fruit covers about 30-45 % of the image, each labelled with the array's gradient measured
# there (it points back). 3DMTS stops at its best view, so the paper's data has no such view,
# and a CNN trained on it can keep driving the camera on (docs/overshoot.md).
defaults:
  - paper
  - _self_
beyond_best_view: [0.005, 0.01, 0.015, 0.02, 0.03]
