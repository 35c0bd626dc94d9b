# A controller that knows when it does not know: Deep-3DMTS's network with a last-layer Laplace
# uncertainty per step; where it passes a threshold set on the validation split (rule: the first
# validation quantile q = 0.75, 0.80, ..., 0.95 above which the mean cosine error of the gradient
# reaches error_tolerance; mts.pipeline.uncertainty), the step is the 3DMTS array's instead.
_target_: mts.pipeline.methods.hybrid_method
prepare: mts.pipeline.uncertainty.laplace_for   # fits and calibrates once, before any trial
name: hybrid
label: Hybrid (Laplace)
grad_window: 3
checkpoint: null          # the Deep-3DMTS network: null = evaluation.checkpoint, else the recipe
recipe: run
error_tolerance: 0.05     # mean cosine error (1 - cos, ≈18°) above which the network is not trusted
