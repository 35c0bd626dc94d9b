# A controller that knows when it does not know: Deep-3DMTS's network in a small deep ensemble
# with the same recipe trained at the training seeds below (cached like any model); its
# uncertainty is the spread of the members' gradient directions, 1 - |mean of their unit
# gradients|. Where it passes a threshold set on every step of 3DMTS's paths in fresh scenes
# (rule: the first quantile q = 0.75, 0.80, ..., 0.95 of those steps above which the mean cosine
# error of the gradient reaches error_tolerance; mts.pipeline.uncertainty), the step is the
# 3DMTS array's.
_target_: mts.pipeline.methods.hybrid_method
prepare: mts.pipeline.uncertainty.ensemble_for   # trains the members if needed, calibrates, before any trial
read_prepared: mts.pipeline.uncertainty.read_calibration   # trial workers read the fit from the run folder
name: hybrid
label: Hybrid (ensemble)
grad_window: 3
checkpoint: null          # the first member: null = evaluation.checkpoint, else the recipe
recipe: run
ensemble_seeds: [1, 2]    # train.seed of the other members
error_tolerance: 0.05
calibration_seed: 300000  # the calibration scenes' first seed, off the training data's and the trials'
calibration_trajectories: 12   # 3DMTS paths drawn as the trials are (scene, start offset, segmentation)
