"""What the network regresses, shared by training and inference (which needs no Lightning)."""

# What the network regresses, in order: the 3DMTS gradient (Deep-3DMTS, model.n_outputs 3), then
# the orientation correction and the fruit size (deep_3dmts_full, 6). A model regresses the first
# n_outputs of them.
TARGETS = ("grad_x", "grad_y", "grad_z", "drot_x", "drot_y", "fruit_size")
# Training sees each target times its scale, so that the summed squared error weighs drot's
# radians (~0.01) and the size fraction (~0.1) about like the gradient (~1 /m); predictions are
# divided back. The gradient's scale is 1, so a 3-output model trains and predicts as before.
TARGET_SCALES = (1.0, 1.0, 1.0, 100.0, 100.0, 10.0)

# Where each target's value comes from the fruit's place in the image: the orientation correction
# is the centring rule's (mts.control.orientation), gain * FOV * offset / size per axis, so a
# training image moved by whole pixels (train.jitter_px) moves its target with it. The gradient and
# the size are taken as unchanged by such a shift (a small turn of the camera about its centre).
ROTATION_TARGETS = {"drot_x": "v", "drot_y": "u"}  # which pixel axis each one follows


def moves_with_image(n_outputs: int) -> bool:
    """Whether any of the first `n_outputs` targets follows the fruit's place in the image."""
    return any(name in ROTATION_TARGETS for name in TARGETS[:n_outputs])


def shift_response(n_outputs: int, input_size: int, fov_rad: float, orientation_gain: float) -> tuple | None:
    """(per_dx, per_dy): how the first `n_outputs` targets, as training sees them (scaled), change
    when the image moves one input pixel right (u) and down (v); None when none of them depends on
    where the fruit is, so that the gradient-only network trains exactly as before.

    The centring rule gives rot_x = -gain * theta_v and rot_y = +gain * theta_u, with theta =
    FOV * offset / size; an input pixel is size / input_size image pixels. A target inside the
    rule's dead zone (|theta| < min_rotation, 0.002 rad) is taken as from theta 0: off by at most
    gain * min_rotation (1 mrad)."""
    if not moves_with_image(n_outputs):
        return None
    names = TARGETS[:n_outputs]
    per_px = orientation_gain * fov_rad / input_size
    per_dx = tuple(per_px * scale if ROTATION_TARGETS.get(name) == "u" else 0.0
                   for name, scale in zip(names, TARGET_SCALES))
    per_dy = tuple(-per_px * scale if ROTATION_TARGETS.get(name) == "v" else 0.0
                   for name, scale in zip(names, TARGET_SCALES))
    return per_dx, per_dy
