# Deep-3DMTS with no segmentation in the loop: the network also predicts what Deep-3DMTS takes
# from segmentation, the orientation correction (drot_x, drot_y) and the fruit size, so the
# translation, the orientation step and both stop rules come from one image and the CNN.
# Segmentation runs after the episode, for the metrics only.
_target_: mts.pipeline.methods.full_cnn_method
name: deep_3dmts_full
label: Deep-3DMTS, no segmentation
grad_window: 3
checkpoint: null   # a trained 6-output .ckpt; null = evaluation.checkpoint (which must then regress 6 values), else the recipe
recipe: run        # trained by this run's dataset and train settings, with the model keys below
model:
  n_outputs: 6     # (grad_x, grad_y, grad_z, drot_x, drot_y, fruit_size): its own model key
train:
  # Training images moved by up to this angle of the view (train.jitter_px = 16 px at the fast
  # recipe's 128 px input, 28 px at the paper recipe's 224), the orientation targets moved with them
  # (mts.models.targets.shift_response): the training data's 3DMTS keeps the fruit centred, so
  # without it the network never sees the off-centre starts it must turn towards.
  jitter_deg: 7.5
