# lightning.pytorch.Trainer for the fine-tuning, built from _target_ (override any flag with
# trainer.KEY=VALUE, add one with +trainer.KEY=VALUE). Filled in at run time: precision
# (train.precision, auto resolved), enable_progress_bar (off: `progress` shows one bar for the
# whole training), callbacks, logger and default_root_dir (the model's cache entry).
_target_: lightning.pytorch.Trainer
max_epochs: ${train.epochs}
accelerator: auto
devices: 1
deterministic: true        # with the seeds, repeatable bit for bit on the CPU
enable_model_summary: false
num_sanity_val_steps: 0
log_every_n_steps: 1
limit_train_batches: ${train.limit_train_batches}
limit_val_batches: ${train.limit_val_batches}
