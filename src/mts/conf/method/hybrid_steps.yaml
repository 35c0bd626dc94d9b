# The hybrid (hybrid.yaml) with its ensemble measured in millimetres of the step: the members'
# disagreement is step_gain times the RMS distance of their gradients from the mean, and the
# error it is calibrated against is how far the network's step lands from the array's. Near the
# best view every step is short, so there the members' differing directions no longer send it
# to the array (docs/methods.md). The threshold rule is hybrid.yaml's, on those errors.
_target_: mts.pipeline.methods.hybrid_method
prepare: mts.pipeline.uncertainty.ensemble_steps_for   # trains the members if needed, calibrates, before any trial
read_prepared: mts.pipeline.uncertainty.read_calibration
name: hybrid_steps
label: Hybrid (ensemble, steps)
grad_window: 3
checkpoint: null
recipe: run
ensemble_seeds: [1, 2]
step_tolerance_mm: 3.0    # 18° (hybrid.yaml's 0.05 cosine error) of a 1 cm step, 2 sin(9°) x 10 mm
calibration_seed: 300000  # the calibration scenes, as in hybrid.yaml
calibration_trajectories: 12
