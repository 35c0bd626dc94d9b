# The reference method alone on trials.n_trials eligible scenes (the scene's own starts).
_target_: mts.experiments.baseline.BaselineRunner
