# @package _global_
# A user's experiment (examples/occlusion_census.py): the start occlusion of the first
# trials.n_trials eligible scenes. Run it with the folder on the search path and the module on
# PYTHONPATH:
#   PYTHONPATH=examples python -m mts.experiments --config-dir examples/conf +experiment=occlusion_census
runner:
  _target_: occlusion_census.OcclusionCensus
  bins: 5
progress: false
trials:
  n_trials: 6
  seed: 1000
