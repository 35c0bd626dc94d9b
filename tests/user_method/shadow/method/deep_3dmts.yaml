# A user's copy under a shipped method's name: Hydra puts the shipped configs first, so this file
# would lose silently; the run refuses it in one line instead (tests/test_bad_input.py).
_target_: mts.pipeline.methods.cnn_method
name: deep_3dmts
label: My Deep-3DMTS
grad_window: 2
checkpoint: null
recipe: run
