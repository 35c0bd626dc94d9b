# The original fine-tuning recipe (paper Table 2's selected values, reference doc "Deep-3DMTS").
epochs: 50
batch_size: 64
lr: 1.0e-5              # on the summed squared error, so the effective step is large
momentum: 0.9
lr_decay_epoch: 25      # lr x lr_decay_factor after this many epochs
lr_decay_factor: 0.01
jitter_px: 0            # random translation of training images, px
precision: auto         # auto | bf16-mixed | 32-true
seed: 0
dataset_dir: null       # an existing dataset folder; null = generate or reuse the configured one
limit_train_batches: 1.0
limit_val_batches: 1.0
