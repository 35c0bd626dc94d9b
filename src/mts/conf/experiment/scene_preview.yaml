# @package _global_
# A picture of one scene (trials.seed): the overview and the nine start views, and scene.json.
# python -m mts.experiments +experiment=scene_preview scene=greenhouse trials.seed=0
defaults:
  - override /runner: preview
trials:
  seed: 0
