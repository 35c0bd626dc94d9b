# @package _global_
# OOD variant: Table 1 with a second occluding leaf, drawn with the first one's ranges.
defaults:
  - /scene@evaluation.scene: table1_plus
evaluation:
  scene:
    extra_leaves: ["${scene.leaf}"]
