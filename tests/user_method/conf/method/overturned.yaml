# A learned method whose recipe jitters its images by more than half the field of view: refused
# in one line before any work, naming the method's own key and the allowed range.
_target_: mts.pipeline.methods.full_cnn_method
name: overturned
label: Overturned
grad_window: 3
checkpoint: null
recipe: run
model:
  n_outputs: 6
train:
  jitter_deg: 45
