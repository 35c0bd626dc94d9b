# One scene drawn from trials.seed: its images, masks and layout.
_target_: mts.experiments.preview.PreviewRunner
