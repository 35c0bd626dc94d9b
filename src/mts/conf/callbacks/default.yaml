# Lightning callbacks of the fine-tuning, each built from its _target_; add one with
# +callbacks.NAME._target_=... A `dirpath: null` is filled with the model's checkpoints/ folder.
best_checkpoint:           # best.ckpt: lowest val/mse, weights and hyperparameters only (inference)
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: null
  filename: best
  monitor: val/mse
  mode: min
  save_weights_only: true
  enable_version_counter: false
last_checkpoint:           # last.ckpt after every epoch, with what a resume needs
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: null
  filename: last
  enable_version_counter: false
