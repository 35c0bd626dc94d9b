# @package _global_
# Paper Table 2: the fine-tuning hyperparameter search, as a Hydra multirun with the optuna
# sweeper (seeded TPE) minimising the best validation MSE. Writes table2.csv/.md and
# table2_search.png/.pdf in the sweep folder. Launch locally in parallel with
# hydra/launcher=joblib, or on SLURM with hydra/launcher=submitit_slurm (see README).
defaults:
  - override /hydra/sweeper: optuna
  - override /hydra/sweeper/sampler: tpe
  - override /runner: finetune

progress: false

hydra:
  mode: MULTIRUN
  sweeper:
    direction: minimize
    study_name: table2
    storage: null
    n_trials: 20
    n_jobs: 1
    max_failure_rate: 1.0     # a failed trial is recorded as failed; the others go on
    sampler:
      seed: 0
    params:
      train.epochs: int(interval(25, 100))
      train.batch_size: int(interval(40, 128))
      train.lr: tag(log, interval(1e-7, 1e-3))
      train.jitter_px: int(interval(0, 10))
  callbacks:
    table2:
      _target_: mts.cli.callbacks.Table2Writer
