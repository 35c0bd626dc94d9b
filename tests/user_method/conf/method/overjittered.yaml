# A learned method whose recipe jitters its images by more than train.jitter_px allows: refused
# in one line before any work, naming the method's own key.
_target_: mts.pipeline.methods.full_cnn_method
name: overjittered
label: Overjittered
grad_window: 3
checkpoint: null
recipe: run
model:
  n_outputs: 6
train:
  jitter_px: 99
