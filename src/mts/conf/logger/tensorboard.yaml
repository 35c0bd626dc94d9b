# The CSV log plus an offline TensorBoard log in tensorboard/ (`tensorboard --logdir` on the
# model's cache entry). Any other Lightning logger: +logger.NAME._target_=CLASS.
defaults:
  - csv
  - _self_
tensorboard:
  _target_: lightning.pytorch.loggers.TensorBoardLogger
  name: tensorboard
  version: ""
