# The CSV log, csv/metrics.csv in the model's cache entry. Fig. 3, metrics.json and resumed
# trainings read it, so every logger choice keeps it. save_dir is filled at run time.
csv:
  _target_: lightning.pytorch.loggers.CSVLogger
  name: csv
  version: ""
