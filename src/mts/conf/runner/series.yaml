# An evaluation series (Table 3): data, model, every method of evaluation.methods on the same trials.
_target_: mts.experiments.series.SeriesRunner
