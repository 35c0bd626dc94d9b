# @package _global_
# OOD variant: Table 1 with one neighbouring fruit like the target, 10-14 cm from it across the
# view (in the start view); the target tracked among them.
defaults:
  - /scene@evaluation.scene: table1_plus
  - /segmentation@evaluation.segmentation: hsv_red_tracked
evaluation:
  scene:
    neighbours:
      count: [1, 1]
