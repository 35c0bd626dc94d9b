"""What the network regresses, shared by training and inference (which needs no Lightning)."""

# What the network regresses, in order: the 3DMTS gradient (Deep-3DMTS, model.n_outputs 3), then
# the orientation correction and the fruit size (deep_3dmts_full, 6). A model regresses the first
# n_outputs of them.
TARGETS = ("grad_x", "grad_y", "grad_z", "drot_x", "drot_y", "fruit_size")
# Training sees each target times its scale, so that the summed squared error weighs drot's
# radians (~0.01) and the size fraction (~0.1) about like the gradient (~1 /m); predictions are
# divided back. The gradient's scale is 1, so a 3-output model trains and predicts as before.
TARGET_SCALES = (1.0, 1.0, 1.0, 100.0, 100.0, 10.0)
