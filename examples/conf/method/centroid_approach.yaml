# A user's method: approach along the ray through the fruit's centroid (examples/centroid_approach.py).
_target_: centroid_approach.centroid_approach
name: centroid_approach
label: Centroid approach
grad_window: 3
gain: 12.0          # 1/m: the step is controller.step_gain * gain (12 mm) far from the target
target_size: 0.30   # the fruit share of the image at which the approach stops
