# Deep-3DMTS (paper section 3): the ResNet18's gradient from the reference camera alone;
# segmentation of that one image for the orientation step, the stop rules and the metrics.
_target_: mts.pipeline.methods.cnn_method
name: deep_3dmts
label: Deep-3DMTS
grad_window: 3     # N of the stop rule's running mean (reference doc: 3 for Deep-3DMTS)
checkpoint: null   # a trained .ckpt of its own; null = evaluation.checkpoint, else the recipe
recipe: run        # run = trained by this run's dataset, model and train settings (cached); null = none
