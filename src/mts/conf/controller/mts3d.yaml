# The 3DMTS update and stop rules (reference doc "Update step" and "Termination").
w1: 1.0                 # pixel weight, Table 1
w2: 0.0                 # mobility weight, Table 1
step_gain: 0.001        # lambda: translation [m] = lambda * grad f [1/m]
grad_stop: 1.5          # stop when the running mean of |grad f| is below this
grad_window: 5          # N of the running mean for 3DMTS (the training data's servo and method/3dmts.yaml)
size_stop: 0.40         # stop when the fruit covers this fraction of the image
max_steps: 125
orientation_gain: 0.5   # half of the centroid angle is corrected per step
min_rotation: 0.002     # rad, smaller corrections are ignored
