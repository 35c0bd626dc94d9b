# @package _global_
# OOD variant: Table 1 with its leaf 1.5 times as long and as wide.
defaults:
  - /scene@evaluation.scene: table1
evaluation:
  scene:
    leaf:
      length: 0.21
      width: 0.1125
