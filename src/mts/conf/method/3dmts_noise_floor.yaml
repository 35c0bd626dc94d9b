# 3DMTS against itself: the baseline from a start moved 1 mm in a seeded random direction (the
# same direction for a trial in every run). Its final-position Δ to 3dmts is the smallest a
# method can be expected to reach on these scenes: the noise floor beside the methods in Table 3.
_target_: mts.control.methods.array_method
name: 3dmts_noise_floor
label: 3DMTS, start moved 1 mm
grad_window: ${controller.grad_window}
start_shift: 0.001   # m
