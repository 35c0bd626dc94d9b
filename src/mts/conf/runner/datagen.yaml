# The training data, generated or taken from the cache.
_target_: mts.experiments.datagen.DatagenRunner
