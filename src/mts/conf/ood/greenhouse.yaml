# @package _global_
# OOD variant: the greenhouse plant, the target tracked among its neighbouring fruit.
defaults:
  - /scene@evaluation.scene: greenhouse
  - /segmentation@evaluation.segmentation: hsv_red_tracked
