# A learned method that names neither a checkpoint nor a recipe: refused before any work.
_target_: mts.pipeline.methods.cnn_method
name: untrained
label: Untrained
grad_window: 3
checkpoint: null
recipe: null
