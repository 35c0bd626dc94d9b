# The hybrid with a deep ensemble for its uncertainty: the Deep-3DMTS network and the same recipe
# trained with the training seeds below (cached like any model); the uncertainty is the spread of
# the members' gradient directions, 1 - |mean of their unit gradients|. Where it passes the
# threshold set on the validation split (the rule of hybrid.yaml), the step is the 3DMTS array's.
_target_: mts.pipeline.methods.hybrid_method
prepare: mts.pipeline.uncertainty.ensemble_for   # trains the members if needed, calibrates, before any trial
name: hybrid_ensemble
label: Hybrid (ensemble)
grad_window: 3
checkpoint: null          # the first member: null = evaluation.checkpoint, else the recipe
recipe: run
ensemble_seeds: [1, 2]    # train.seed of the other members
error_tolerance: 0.05
