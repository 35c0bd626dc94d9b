# The randomised training data with the views past each trajectory's best view
# (conf/dataset/randomized_beyond_best_view.yaml) plus twelve beside it: the camera moved 1, 2
# and 3 cm to either side along its own x and y from 3DMTS's end pose and turned to centre the
# fruit, each labelled with the array's gradient measured there. Along the trajectories alone
# every view at the best view's fruit size has a small gradient, so a CNN learns to stop at that
# size wherever it is; in the greenhouse Deep-3DMTS stopped about 25 mm beside 3DMTS's end,
# where the array's gradient was still about 5 /m (docs/scenes.md, "Greenhouse blocks").
defaults:
  - randomized_beyond_best_view
  - _self_
beyond_best_view: [0.005, 0.01, 0.015, 0.02, 0.03,
                   [0.01, 0.0, 0.0], [-0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, -0.01, 0.0],
                   [0.02, 0.0, 0.0], [-0.02, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, -0.02, 0.0],
                   [0.03, 0.0, 0.0], [-0.03, 0.0, 0.0], [0.0, 0.03, 0.0], [0.0, -0.03, 0.0]]
